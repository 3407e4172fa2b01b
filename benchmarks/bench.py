"""Speed of the thesis simulations against their targets, as medians of repeated runs.

    .venv/bin/python benchmarks/bench.py [--repeats 5] [--sweep-points 12] [--json FILE]

Prints, for each target, the measured figure, the target, and pass/short, and writes the
same as JSON. The baseline is measured in the same run, because these machines are
noisy: the bare arm (the URDF MultibodyPlant alone, continuous, motors off, moving from
the thesis start pose at 0.1 rad/s per joint), logged every 2 ms like the full diagram,
with the same integrator settings, over the same simulated time. Simulation times cover
AdvanceTo only, after the diagram is built and its context initialised.

Every case of diagrams.studies.benchmark.shipped_cases (each shipped scenario, both
task-frame modes, and each baseline controller) gets one row: its median time, its
real-time factor and its ratio to the bare arm, each round timing the bare arm and then
every case once, so a slow spell of the machine weighs on all alike; and its distance
from a tight run (diagrams/accuracy.py). The sweep target runs 2 × sweep-points
thesis_ch4 runs of 10 s in series and on 2 workers (benchmarks/sweep_throughput.py,
which also splits the per-run overhead); the suite target runs `contour benchmark` on
the default suite, 2 workers, from scratch.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput
from sweep_throughput import make_sweep, time_sweep  # benchmarks/, beside this file
from sweep_throughput import report as sweep_report

from contour_tracking.diagrams.accuracy import TIGHT_ACCURACY, compare_to_tight
from contour_tracking.diagrams.build import build_diagram, simulate, start_positions
from contour_tracking.diagrams.scenario import Scenario, load_scenario
from contour_tracking.diagrams.studies.benchmark import shipped_cases
from contour_tracking.systems.scara_arm import AddScaraArm

REPO = Path(__file__).resolve().parent.parent
SUITE = REPO / "benchmarks" / "suites" / "default.yaml"


def time_bare_arm(scenario: Scenario) -> tuple[float, int]:
    """(AdvanceTo wall time [s], derivative evaluations) of the bare arm."""
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, params=scenario.arm)
    motors_off = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
    builder.Connect(motors_off.get_output_port(), plant.get_actuation_input_port())
    LogVectorOutput(plant.get_state_output_port(), builder, scenario.controller.period)
    simulator = Simulator(builder.Build())
    ApplySimulatorConfig(scenario.simulator, simulator)
    plant_context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(plant_context, start_positions(scenario))
    plant.SetVelocities(plant_context, [0.1, 0.1])
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration)
    return time.perf_counter() - start, simulator.get_integrator().get_num_derivative_evaluations()


def time_scenario(scenario: Scenario) -> tuple[float, int]:
    """(simulation wall time [s], derivative evaluations) of the scenario's diagram."""
    result = simulate(scenario, build_diagram(scenario))
    if result.diverged is not None:
        raise RuntimeError(str(result.diverged))
    return result.wall_time, result.derivative_evaluations


def _median(fn, repeats: int) -> tuple[float, list[float]]:
    times = [fn() for _ in range(repeats)]
    return statistics.median(times), times


def _reproduce_wall_time(repeats: int) -> tuple[float, list[float]]:
    """The README's main command end to end, imports included, in a fresh process."""
    out = REPO / "out" / "benchmark_reproduce"

    def once():
        start = time.perf_counter()
        subprocess.run(
            [
                sys.executable,
                "-m",
                "contour_tracking.diagrams.cli",
                "reproduce",
                "--out",
                str(out),
            ],
            check=True,
            capture_output=True,
        )
        return time.perf_counter() - start

    return _median(once, repeats)


def _memory_mb(duration: float) -> tuple[float, float]:
    """(peak resident memory, bytes of the returned logs) [MB] of a fresh process
    simulating thesis_ch4 for `duration` seconds."""
    code = (
        "import resource; from contour_tracking.diagrams.build import simulate; "
        "from contour_tracking.diagrams.scenario import load_scenario; "
        f"r = simulate(load_scenario('thesis_ch4', ['duration={duration}'])); "
        "print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "
        "sum(a.nbytes for a in r.logs.values()))"
    )
    kb, log_bytes = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True
    ).stdout.split()[-2:]
    return int(kb) / 1024.0, int(log_bytes) / 1e6


def _row(name: str, measured: float, target: float, unit: str, higher_is_better: bool):
    ok = measured >= target if higher_is_better else measured <= target
    sign = "≥" if higher_is_better else "≤"
    return {
        "target": name,
        "measured": measured,
        "goal": f"{sign} {target:g} {unit}",
        "status": "pass" if ok else "short",
    }


def _time_cases(cases: dict, repeats: int) -> tuple[dict, list[float]]:
    """Per case (median s, median ratio to the bare arm, derivative evaluations), and the
    bare arm's times: `repeats` rounds of the bare arm, then each case once."""
    bare_arm = load_scenario("thesis_ch4")
    times = {name: [] for name in cases}
    ratios = {name: [] for name in cases}
    evaluations, bare_times = {}, []
    for _ in range(repeats):
        bare, _ = time_bare_arm(bare_arm)
        bare_times.append(bare)
        for name, scenario in cases.items():
            seconds, evaluations[name] = time_scenario(scenario)
            times[name].append(seconds)
            ratios[name].append(seconds / bare)
    return {
        name: (statistics.median(times[name]), statistics.median(ratios[name]), evaluations[name])
        for name in cases
    }, bare_times


def _suite_wall_time() -> float:
    """`contour benchmark` on the default suite, 2 workers, into an empty folder [s]."""
    out = REPO / "out" / "benchmark_suite"
    shutil.rmtree(out, ignore_errors=True)
    start = time.perf_counter()
    subprocess.run(
        [
            sys.executable,
            "-m",
            "contour_tracking.diagrams.cli",
            "benchmark",
            str(SUITE),
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--sweep-points", type=int, default=12, help="wall stiffnesses × 2")
    parser.add_argument("--no-suite", action="store_true", help="skip the suite's timing")
    parser.add_argument("--json", default="out/benchmark.json")
    args = parser.parse_args(argv)
    ch4 = load_scenario("thesis_ch4")
    cases = shipped_cases()
    timed, bare_times = _time_cases(cases, args.repeats)
    bare = statistics.median(bare_times)
    bare_evaluations = time_bare_arm(ch4)[1]
    accuracy = {name: compare_to_tight(scenario) for name, scenario in cases.items()}
    reproduce, reproduce_times = _reproduce_wall_time(max(1, args.repeats // 2))
    suite = None if args.no_suite else _suite_wall_time()
    (memory_10, logs_10), (memory_100, logs_100) = _memory_mb(10.0), _memory_mb(100.0)
    sweep = make_sweep(ch4.duration, args.sweep_points)
    series = sweep_report("sweep, series (1 worker)", *time_sweep(sweep, workers=1), 1)
    pair = sweep_report("sweep, 2 workers", *time_sweep(sweep, workers=2), 2)
    sweep_ratio = pair["runs_per_min"] / series["runs_per_min"]
    full, ch4_ratio, full_evaluations = timed["thesis_ch4"]
    rows = [
        _row("thesis_ch4 / bare arm, same 10 s and integrator", ch4_ratio, 4, "x", False),
        _row("contour reproduce end to end", reproduce, 20, "s", False),
        *(
            []
            if suite is None
            else [_row("default benchmark suite, 2 workers", suite, 600, "s", False)]
        ),
        _row("peak memory, 100 s simulation", memory_100, 600, "MB", False),
        # Linear growth: 10x the simulated time gives 10x the log (within 1 %).
        _row("log memory, 100 s / 10 s", logs_100 / logs_10, 10.1, "x", False),
        _row("sweep throughput, 2 workers / 1", sweep_ratio, 1.8, "x", True),
        *(
            _row(f"{name}: real-time factor", cases[name].duration / seconds, 25, "x", True)
            for name, (seconds, _, _) in timed.items()
        ),
        *(
            _row(f"{name}: F_N vs tight run, RMS", a["F_N_rms"], 0.05, "N", False)
            for name, a in accuracy.items()
        ),
        *(
            _row(f"{name}: tip vs tight run, RMS", a["tip_rms"], 1e-5, "m", False)
            for name, a in accuracy.items()
        ),
    ]
    report = {
        "machine": {"cpus": len(os.sched_getaffinity(0)), "python": sys.version},
        "repeats": args.repeats,
        "cases": {
            name: {
                "median_s": seconds,
                "bare_arm_ratio": ratio,
                "derivative_evaluations": evaluations,
                "accuracy": accuracy[name],
            }
            for name, (seconds, ratio, evaluations) in timed.items()
        },
        "bare_arm": {
            "median_s": bare,
            "times_s": bare_times,
            "derivative_evaluations": bare_evaluations,
        },
        "tight_accuracy": TIGHT_ACCURACY,
        "reproduce": {"median_s": reproduce, "times_s": reproduce_times},
        "suite_s": suite,
        "memory_mb": {"10 s": memory_10, "100 s": memory_100},
        "log_mb": {"10 s": logs_10, "100 s": logs_100},
        "sweep": {"series": series, "2 workers": pair},
        "targets": rows,
    }
    print(f"bare arm {bare:.3f} s (median of {args.repeats} rounds); one row a case:")
    width = max(len(name) for name in cases)
    header = ("median", "real time", "/ bare", "F_N Δ", "tip Δ")
    print(f"{'case':<{width}}  " + "  ".join(f"{h:>9}" for h in header))
    for name, (seconds, ratio, _) in timed.items():
        a = accuracy[name]
        print(
            f"{name:<{width}}  {seconds:>8.3f}s  {cases[name].duration / seconds:>8.1f}x  "
            f"{ratio:>8.2f}x  {a['F_N_rms']:>8.2g}N  {a['tip_rms']:>8.2g}m"
        )
    print(
        f"peak memory 10 s: {memory_10:.0f} MB, 100 s: {memory_100:.0f} MB; logs "
        f"{logs_10:.2f} MB and {logs_100:.2f} MB"
    )
    # The integrator's work, to read the ratio by: the closed loop rests on the wall from
    # 6 s on, where the stiff joint friction halves the stable step.
    print(
        f"derivative evaluations: thesis_ch4 {full_evaluations}, bare arm {bare_evaluations}; "
        f"per evaluation: {full / full_evaluations * 1e6:.1f} µs and "
        f"{bare / bare_evaluations * 1e6:.1f} µs"
    )
    differ = [n for n, a in accuracy.items() if len(set(a["verdicts"].values())) > 1]
    print(
        "contact verdicts (status, lift-offs) at the default and the tight accuracy: "
        + (f"differ for {', '.join(differ)}" if differ else f"the same for all {len(cases)}")
    )
    width = max(len(r["target"]) for r in rows)
    for r in rows:
        print(f"{r['target']:<{width}}  {r['measured']:>10.4g}  {r['goal']:<10}  {r['status']}")
    out = Path(args.json)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
