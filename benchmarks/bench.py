"""Speed of the thesis simulations, as medians over repeated runs, against the bare arm.

    .venv/bin/python benchmarks/bench.py [--repeats 5] [--json out/benchmark.json]

The baseline is measured in the same run, because these machines are noisy: the bare
arm (the URDF MultibodyPlant alone, continuous, motors off, moving from the thesis start pose at
0.1 rad/s per joint), logged every 2 ms like the full diagram, with the same integrator
settings, over the same simulated time. Times cover simulation only, after the diagram
is built and its context initialised.
"""

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from diagrams.build import LOG_PERIOD, build_diagram, simulate, start_positions
from diagrams.scenario import Scenario, load_scenario
from systems.scara_arm import AddScaraArm


def time_bare_arm(scenario: Scenario) -> float:
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, params=scenario.arm)
    motors_off = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
    builder.Connect(motors_off.get_output_port(), plant.get_actuation_input_port())
    LogVectorOutput(plant.get_state_output_port(), builder, LOG_PERIOD)
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(scenario.simulator, simulator)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, start_positions(scenario))
    plant.SetVelocities(plant_context, [0.1, 0.1])
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration)
    return time.perf_counter() - start


def time_scenario(scenario: Scenario) -> float:
    result = simulate(scenario, build_diagram(scenario))
    if result.diverged is not None:
        raise RuntimeError(str(result.diverged))
    return result.wall_time


def median_time(fn, scenario: Scenario, repeats: int) -> tuple[float, list[float]]:
    times = [fn(scenario) for _ in range(repeats)]
    return statistics.median(times), times


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default="out/benchmark.json")
    args = parser.parse_args(argv)
    report = {"repeats": args.repeats}
    for name in ("thesis_ch3", "thesis_ch4"):
        scenario = load_scenario(name)
        bare, bare_times = median_time(time_bare_arm, scenario, args.repeats)
        full, full_times = median_time(time_scenario, scenario, args.repeats)
        report[name] = {
            "simulated_s": scenario.duration,
            "median_s": full,
            "times_s": full_times,
            "real_time_factor": scenario.duration / full,
            "bare_arm_median_s": bare,
            "bare_arm_times_s": bare_times,
            "ratio_to_bare_arm": full / bare,
        }
        print(
            f"{name}: {full:.3f} s for {scenario.duration:g} s simulated "
            f"({scenario.duration / full:.1f}x real time); bare arm {bare:.3f} s; "
            f"ratio {full / bare:.1f}x  (median of {args.repeats})"
        )
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
