"""How far a scenario's trajectory is from a tightly converged run of the same scenario.

The reference is the same scenario integrated by error-controlled third-order
Runge-Kutta at TIGHT_ACCURACY, a thousand times tighter than Drake's default 1e-4,
whatever integrator the scenario itself uses (a fixed-step scheme has no error control
to tighten); the benchmark prints the comparison every time and tests/test_accuracy.py
holds it to the speed issue's bounds. The contact verdicts (status, lift-offs) are
compared too: a lift-off at the default accuracy that the tight run does not have would
be the integrator's, not the controller's.
"""

import numpy as np

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import contact_events, contact_status
from contour_tracking.diagrams.scenario import Scenario, apply_override

TIGHT_ACCURACY = 1e-7


def compare_to_tight(scenario: Scenario) -> dict:
    """RMS differences from the tight run of F_N [N], of the tool tip's y [m] and of the
    tip itself (|Δp|, x and y) [m], and each run's contact verdict: `verdicts` =
    {"default": (status, lift-offs), "tight": ...}."""
    tight = scenario
    for override in (
        "simulator.integration_scheme=runge_kutta3",
        "simulator.use_error_control=true",
        f"simulator.accuracy={TIGHT_ACCURACY}",
    ):
        tight = apply_override(tight, override)
    ours, reference = simulate(scenario), simulate(tight)
    verdicts = {name: _verdict(run) for name, run in (("default", ours), ("tight", reference))}
    ours, reference = ours.logs, reference.logs
    n = min(len(ours["t"]), len(reference["t"]))
    return {
        "F_N_rms": float(np.sqrt(np.mean((ours["F_N"][:n] - reference["F_N"][:n]) ** 2))),
        "y_rms": float(np.sqrt(np.mean((ours["y"][:n] - reference["y"][:n]) ** 2))),
        "tip_rms": float(
            np.sqrt(
                np.mean(
                    (ours["x"][:n] - reference["x"][:n]) ** 2
                    + (ours["y"][:n] - reference["y"][:n]) ** 2
                )
            )
        ),
        "samples": n,
        "verdicts": verdicts,
    }


def _verdict(result) -> tuple[str, int]:
    contact = contact_events(result.logs)
    return contact_status(contact, result.diverged is not None), contact["lift_offs"]
