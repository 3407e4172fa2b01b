"""How far a scenario's trajectory is from a tightly converged run of the same scenario.

The reference is the same scenario integrated by error-controlled third-order
Runge-Kutta at TIGHT_ACCURACY, a thousand times tighter than Drake's default 1e-4,
whatever integrator the scenario itself uses (a fixed-step scheme has no error control
to tighten); the benchmark prints the comparison every time and tests/test_accuracy.py
holds it to the speed issue's bounds.
"""

import numpy as np

from diagrams.build import simulate
from diagrams.scenario import Scenario, apply_override

TIGHT_ACCURACY = 1e-7


def compare_to_tight(scenario: Scenario) -> dict[str, float]:
    """RMS differences of F_N [N] and the tool tip's y [m] from the tight run."""
    tight = scenario
    for override in (
        "simulator.integration_scheme=runge_kutta3",
        "simulator.use_error_control=true",
        f"simulator.accuracy={TIGHT_ACCURACY}",
    ):
        tight = apply_override(tight, override)
    ours, reference = simulate(scenario).logs, simulate(tight).logs
    n = min(len(ours["t"]), len(reference["t"]))
    return {
        "F_N_rms": float(np.sqrt(np.mean((ours["F_N"][:n] - reference["F_N"][:n]) ** 2))),
        "y_rms": float(np.sqrt(np.mean((ours["y"][:n] - reference["y"][:n]) ** 2))),
        "samples": n,
    }
