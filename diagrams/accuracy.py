"""How far a scenario's reported numbers are from a tightly converged run of it.

The reference is the same scenario integrated by error-controlled third-order
Runge-Kutta at TIGHT_ACCURACY, a hundred times tighter than the default (DEFAULT_ACCURACY,
diagrams/scenario.py), whatever integrator the scenario itself uses (a fixed-step scheme
has no error control to tighten). Every number a run reports is compared (quantities():
metrics.json's, the chattering measures, the tuner's Γ and gains), each against its
tolerance in TOLERANCES, which says why; a word or a count (status, lift-offs) must be
equal: a lift-off the tight run does not have would be the integrator's. The claims'
verdicts are compared the same way in diagrams/studies/convergence.py. The benchmark
prints the comparison and tests/test_accuracy.py holds every shipped case to it.
"""

from dataclasses import dataclass

import numpy as np

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import (
    chattering_settling_time,
    compute_metrics,
    first_contact_time,
    torque_smoothness,
)
from contour_tracking.diagrams.scenario import Scenario, apply_override

TIGHT_ACCURACY = 1e-8
SAMPLE = 0.002  # s, the thesis's controller period T: contact events are dated to a sample
# The trajectory's own bounds (the speed issue's): speed must not be bought with accuracy.
F_N_TRAJECTORY = 0.05  # N, RMS of F_N against the tight run's
TIP_TRAJECTORY = 1e-5  # m, RMS of the tool tip's |Δp|


@dataclass(frozen=True)
class Tolerance:
    """|ours − tight| ≤ absolute + relative·|tight|, elementwise; a path's relative part
    is of its largest |value|. None, words and counts (exact=True) must be equal."""

    reason: str
    absolute: float = 0.0
    relative: float = 0.0
    exact: bool = False
    path: bool = False

    def allows(self, ours, tight) -> bool:
        if self.exact or ours is None or tight is None or isinstance(tight, str | bool):
            return ours == tight
        ours, tight = np.asarray(ours, float), np.asarray(tight, float)
        if ours.shape != tight.shape:
            return False
        scale = np.abs(tight).max(initial=0.0) if self.path else np.abs(tight)
        both_nan = np.isnan(ours) & np.isnan(tight)
        return bool(
            np.all(both_nan | (np.abs(ours - tight) <= self.absolute + self.relative * scale))
        )


_EXACT = Tolerance(
    "a word or a count: one the tight run does not have is the integrator's", exact=True
)
_EVENT = Tolerance(
    "a contact event is dated to the 2 ms sample: one sample either way", absolute=SAMPLE * 1.001
)
_FORCE = Tolerance(
    "0.005 N: a quarter of the smallest force difference between two controllers the "
    "benchmark reports (0.02 N), half the last digit of the F_N ranges the report prints",
    absolute=0.005,
)
_POSITION = Tolerance(
    "1e-6 m: the report prints the tangential errors in mm to 3 decimals", absolute=1e-6
)
_ANGLE = Tolerance("0.01°: the normal-angle errors are reported to 2 decimals", absolute=0.01)
_GAMMA = Tolerance(
    "5 %: the chattering verdict is decided by the last 5 % of Γ's rise (SETTLED_FRACTION) "
    "and the smoothness verdict by a growth of 10 % (SMOOTH_GROWTH); plus 0.01 N·m, where "
    "Γ barely grows",
    absolute=0.01,
    relative=0.05,
)
_PEAK = Tolerance(
    "1 %: the impact peak is one sample of a 1e5 N/m impact, the report prints 3 digits",
    relative=0.01,
)
_EFFORT = Tolerance("0.1 %: Σ τ²·Δt is an integral, as converged as the RMS errors", relative=1e-3)
_GAIN = Tolerance(
    "1e-3: the tuner's gains are printed to 3 decimals; they move by λ·ΔK a sample",
    absolute=1e-3,
)
_FRACTION = Tolerance("one sample in a thousand of the run clamped or not", absolute=1e-3)

# Every quantity a run reports, by its name in quantities(): metrics.json's keys (nested
# ones joined by '.'), which every ROW and EFFORT_ROW column is, then the rest.
TOLERANCES = {
    "status": _EXACT,
    "lift_offs": _EXACT,
    "lift_offs_after_bouncing": _EXACT,
    "first_contact_time": _EVENT,
    "bouncing_end_time": _EVENT,
    "window": _EVENT,
    "time_off_wall": Tolerance(
        "each lift-off and landing is dated to a sample: one sample either way for each",
        absolute=2 * SAMPLE * 1.001,
    ),
    "impact_peak_force": _PEAK,
    "settling_time": Tolerance(
        "one sample either way, and 2 % of the time: F_N enters the ±5 % band dated to a "
        "sample, and where it grazes the band's edge the hold of 0.2 s starts a little "
        "earlier or later",
        absolute=SAMPLE * 1.001,
        relative=0.02,
    ),
    "contact_normal_speed": Tolerance(
        "1 %: the peak of |ṗ·n| over the impact window, sampled as the impact peak is",
        relative=0.01,
    ),
    "statistics_note": _EXACT,
    **{
        f"{q}.{s}": _FORCE
        for q in ("normal_force", "normal_force_error")
        for s in ("min", "max", "rms")
    },
    **{f"tangential_position_error.{s}": _POSITION for s in ("min", "max", "rms")},
    **{f"normal_angle_error.{s}": _ANGLE for s in ("min", "max", "rms", "max_abs")},
    "torque_saturation": _FRACTION,
    "torque_chattering": _GAMMA,
    "torque_effort": _EFFORT,
    "torque_gamma_early": _GAMMA,
    "torque_gamma_late": _GAMMA,
    "smooth_torques": _EXACT,
    "u_pid_chattering": _GAMMA,
    "chattering_settling_time": Tolerance(
        "one sample either way, and 2 % of the time: the tail of Γ's rise is shallow",
        absolute=SAMPLE * 1.001,
        relative=0.02,
    ),
    "tuner_gamma": Tolerance(_GAMMA.reason, relative=_GAMMA.relative, path=True),
    "k_V_final": _GAIN,
    "k_F_final": _GAIN,
}


def tight(scenario: Scenario) -> Scenario:
    """The scenario at TIGHT_ACCURACY, error-controlled RK3."""
    for override in (
        "simulator.integration_scheme=runge_kutta3",
        "simulator.use_error_control=true",
        f"simulator.accuracy={TIGHT_ACCURACY}",
    ):
        scenario = apply_override(scenario, override)
    return scenario


def quantities(result) -> dict:
    """Every number `result` (a SimulationResult) reports, flat, named as in TOLERANCES:
    compute_metrics' (metrics.json), torque smoothness and the elbow's and base's
    chattering settling times, Γ of U_PID over the window (eq. 4.1, per term), and the
    tuner's Γ path and final gains where it runs."""
    logs = result.logs
    metrics = compute_metrics(
        logs, diverged=result.diverged is not None, torque_limits=result.torque_limits
    )
    flat = {}
    for key, value in metrics.items():
        if isinstance(value, dict):
            flat.update({f"{key}.{k}": v for k, v in value.items()})
        else:
            flat[key] = value
    flat.update(torque_smoothness(logs, metrics))
    touched = first_contact_time(logs) is not None
    flat["chattering_settling_time"] = (
        [chattering_settling_time(logs, joint) for joint in (0, 1)] if touched else None
    )
    start = metrics["window"][0]
    if "u_pid" in logs:
        window = logs["u_pid"][logs["t"] >= start] if start is not None else logs["u_pid"][:0]
        flat["u_pid_chattering"] = np.abs(np.diff(window, axis=0)).sum(axis=0).tolist()
    if "gamma" in logs:
        flat["tuner_gamma"] = logs["gamma"]
        flat["k_V_final"], flat["k_F_final"] = float(logs["k_V"][-1]), float(logs["k_F"][-1])
    return flat


def compare_quantities(ours: dict, reference: dict) -> dict:
    """name → {"ours", "tight", "holds"} for every quantity of either run (KeyError for a
    quantity without a tolerance: every reported number must have one)."""
    return {
        name: {
            "ours": ours.get(name),
            "tight": reference.get(name),
            "holds": TOLERANCES[name].allows(ours.get(name), reference.get(name)),
        }
        for name in dict.fromkeys([*ours, *reference])
    }


def compare_to_tight(scenario: Scenario) -> dict:
    """The scenario against its tight run: RMS differences of F_N [N], of the tool tip's
    y and of the tip itself (|Δp|) [m]; `quantities`: compare_quantities of every
    reported number; `failures`: the quantities (and trajectory bounds) outside their
    tolerance."""
    ours, reference = simulate(scenario), simulate(tight(scenario))
    compared = compare_quantities(quantities(ours), quantities(reference))
    a, b = ours.logs, reference.logs
    n = min(len(a["t"]), len(b["t"]))

    def rms(*signals) -> float:
        return float(np.sqrt(np.mean(sum((a[s][:n] - b[s][:n]) ** 2 for s in signals))))

    trajectory = {"F_N_rms": rms("F_N"), "y_rms": rms("y"), "tip_rms": rms("x", "y")}
    failures = [name for name, c in compared.items() if not c["holds"]]
    if trajectory["F_N_rms"] > F_N_TRAJECTORY:
        failures.append("F_N_rms")
    if trajectory["tip_rms"] > TIP_TRAJECTORY:
        failures.append("tip_rms")
    return {**trajectory, "samples": n, "quantities": compared, "failures": failures}
