"""The cost of one sample of each Python LeafSystem in the loop, alone, inputs fixed.

    .venv/bin/python benchmarks/update_cost.py [--repeats 7] [--calls 20000]

For each built-in controller (known and estimated frame where it has both) and the fuzzy
tuner: the median over `repeats` of the mean time of one discrete update [µs], the
tuner's step output, beside the same measure of a LeafSystem whose update does nothing
(the price of Drake calling Python once), measured in the same rounds. The update is
called through the system's own event dispatch (EvalUniquePeriodicDiscreteUpdate), as
the Simulator does, on a context whose inputs are fixed at a pose in contact; each call
is preceded by a change of time, so no cached value is reused (the tuner's update then
computes its step output too, as it does once per sample in a run).
"""

import argparse
import statistics
import time

from pydrake.systems.framework import LeafSystem

from contour_tracking.diagrams.build import CONTROLLERS
from contour_tracking.diagrams.scenario import Scenario, load_scenario
from contour_tracking.systems.fuzzy_tuner import FuzzyFeedforwardTuner, FuzzyTunerParameters
from contour_tracking.systems.port_layout import NamedPorts
from contour_tracking.systems.task_frame import EstimatedFrame

INPUTS = {  # at the thesis wall, in contact: (q1, q2, q̇1, q̇2), F, references, gains
    "arm_state": [0.45, 1.3, 0.01, -0.02],
    "force_measured": [-10.0, 0.2],
    "references": [10.0, 0.01, 0.37],
    "feedforward_gains": [1.5, 1.5],
    "u_pid": [3.0, -1.0],
    "tracking_errors": [0.001, 0.2, 0.003],
}


class _Nothing(LeafSystem):
    """One periodic update that does nothing."""

    def __init__(self):
        super().__init__()
        self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(0.002, 0.0, lambda context, state: None)


def _systems() -> dict:
    surface = load_scenario("thesis_ch3").wall.geometry()
    systems = {"nothing (Drake calling Python)": _Nothing()}
    for params_type, make in CONTROLLERS.items():
        for frame in (None, EstimatedFrame()):
            params = params_type() if frame is None else params_type(frame=frame)
            if params.errors("controller"):
                continue  # a law that needs the known contour
            system = make(Scenario(controller=params), surface)
            name = type(system.leaf).__name__ + ("" if frame is None else ", estimated")
            systems[name] = system
    systems["FuzzyFeedforwardTuner"] = NamedPorts(
        FuzzyFeedforwardTuner(params=FuzzyTunerParameters())
    )
    return systems


def _per_call(system, calls: int) -> float:
    """Mean seconds of one update (with the tuner's step, which its update reads)."""
    context = system.CreateDefaultContext()
    for index in range(system.num_input_ports()):
        port = system.get_input_port(index)
        port.FixValue(context, INPUTS[port.get_name()])
    start = time.perf_counter()
    for k in range(calls):
        context.SetTime(k * 0.002)  # a new instant: nothing cached is reused
        system.EvalUniquePeriodicDiscreteUpdate(context)
    return (time.perf_counter() - start) / calls


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args(argv)
    systems = _systems()
    times = {name: [] for name in systems}
    for _ in range(args.repeats):
        for name, system in systems.items():
            times[name].append(_per_call(system, args.calls))
    width = max(len(name) for name in systems)
    nothing = statistics.median(times["nothing (Drake calling Python)"])
    print(f"{'system':<{width}}  {'µs/update':>9}  {'/ nothing':>9}")
    for name, samples in times.items():
        median = statistics.median(samples)
        print(f"{name:<{width}}  {median * 1e6:>9.2f}  {median / nothing:>9.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
