"""The thesis's numbers and claims (SPEC §6), each measured on our logs and judged.

Each claim states its test in words next to the code, so the report's "holds" column is
traceable: a thesis number, our number, and the criterion that compares them.
"""

from dataclasses import dataclass

import numpy as np

from diagrams.metrics import SMOOTH_GROWTH, compute_metrics, torque_smoothness

# Tolerances of the judgements, each stated once.
RANGE_TOLERANCE = 1.0  # N, on each end of the thesis's 7.8-12.9 N band
ERROR_BAND = 0.01  # m, the thesis's ±0.01 m tangential error band
TRACKED_FORCE_RMS = 0.5  # N, "achieved to a large extent": RMS error within 5 % of 10 N
STEADY_WINDOW = 2.0  # s, the end of the run over which steadiness is judged
STEADY_POSITION = 5e-4  # m, peak-to-peak of the tangential error that counts as steady
STEADY_FORCE = 0.1  # N, standard deviation of F_N that counts as steady
SETTLED_FRACTION = 0.95  # the chattering is over when Γ reaches this fraction of its end


@dataclass
class Claim:
    chapter: int
    claim: str  # the thesis's words
    thesis: str  # the thesis's number
    ours: str  # our number
    criterion: str  # how the two are compared
    holds: bool


def _is_steady(logs: dict) -> tuple[bool, float, float]:
    """(steady?, tangential error peak-to-peak [m], F_N std [N]) over the last 2 s."""
    last = logs["t"] >= logs["t"][-1] - STEADY_WINDOW
    e_ptp = float(np.ptp(logs["e_s"][last]))
    f_std = float(np.std(logs["F_N"][last]))
    return e_ptp < STEADY_POSITION and f_std < STEADY_FORCE, e_ptp, f_std


def chattering_settling_time(logs: dict, joint: int) -> float:
    """Seconds from first contact until the torque's Γ reaches 95 % of its final value."""
    gamma = logs["gamma_tau"][:, joint]
    contact = compute_metrics(logs)["first_contact_time"]
    rise = gamma - gamma[logs["t"] <= contact][-1] if contact is not None else gamma
    settled = np.flatnonzero(rise >= SETTLED_FRACTION * rise[-1])
    return float(logs["t"][settled[0]] - (contact or 0.0))


def chapter3_claims(logs: dict) -> list[Claim]:
    m = compute_metrics(logs)
    F, e = m["normal_force"], m["tangential_position_error"]
    steady, e_ptp, f_std = _is_steady(logs)
    smooth = torque_smoothness(logs, m)
    early, late = smooth["torque_gamma_early"], smooth["torque_gamma_late"]
    return [
        Claim(
            3,
            "the actual normal force varies between 7.8 and 12.9 N",
            "7.8 to 12.9 N",
            f"{F['min']:.2f} to {F['max']:.2f} N",
            f"each end within {RANGE_TOLERANCE} N",
            abs(F["min"] - 7.8) <= RANGE_TOLERANCE and abs(F["max"] - 12.9) <= RANGE_TOLERANCE,
        ),
        Claim(
            3,
            "the y error varies between −0.01 and 0.01 m",
            "−0.010 to 0.010 m",
            f"{e['min']:.4f} to {e['max']:.4f} m",
            "inside ±0.012 m and reaching at least half of the band on both sides",
            max(abs(e["min"]), abs(e["max"])) <= 1.2 * ERROR_BAND
            and e["min"] <= -ERROR_BAND / 2
            and e["max"] >= ERROR_BAND / 2,
        ),
        Claim(
            3,
            "steady state cannot be reached",
            "no steady state",
            f"last {STEADY_WINDOW:g} s: y error peak-to-peak {e_ptp * 1e3:.3f} mm, "
            f"F_N std {f_std:.3f} N",
            f"not steady: y error peak-to-peak ≥ {STEADY_POSITION * 1e3:g} mm or F_N std ≥ "
            f"{STEADY_FORCE} N",
            not steady,
        ),
        Claim(
            3,
            "the control torques are smooth",
            "smooth",
            f"Γ of τ after the transient {late[0]:.2f}, {late[1]:.2f} N·m "
            f"(up to it: {early[0]:.1f}, {early[1]:.1f} N·m)",
            f"after the transient, each joint's Γ of τ grows by < {SMOOTH_GROWTH:.0%} of its "
            "growth up to it",
            smooth["smooth_torques"],
        ),
    ]


def chapter4_claims(fuzzy: dict, constant: dict) -> list[Claim]:
    mf, mc = compute_metrics(fuzzy), compute_metrics(constant)
    force_rms = mf["normal_force_error"]["rms"]
    late = fuzzy["t"] >= 8.0
    e_ptp_late = float(np.ptp(fuzzy["e_s"][late])) if late.any() else float("nan")
    settling = chattering_settling_time(fuzzy, joint=1)
    rms = {
        name: (mc[key]["rms"], mf[key]["rms"])
        for name, key in (("force", "normal_force_error"), ("y", "tangential_position_error"))
    }
    return [
        Claim(
            4,
            "the 10 N reference is achieved to a large extent",
            "≈ 10 N",
            f"RMS force error {force_rms:.3f} N",
            f"RMS error after the transient < {TRACKED_FORCE_RMS} N",
            force_rms < TRACKED_FORCE_RMS,
        ),
        Claim(
            4,
            "the y position error goes to steady state after 8 seconds",
            "steady after 8 s",
            f"peak-to-peak over t ≥ 8 s: {e_ptp_late * 1e3:.3f} mm",
            f"peak-to-peak < {STEADY_POSITION * 1e3:g} mm",
            e_ptp_late < STEADY_POSITION,
        ),
        Claim(
            4,
            "the elbow chattering at first contact dies before 0.5 seconds",
            "< 0.5 s",
            f"{settling:.3f} s after first contact",
            f"elbow Γ of τ reaches {SETTLED_FRACTION:.0%} of its final value within 0.5 s",
            settling < 0.5,
        ),
        Claim(
            4,
            "the normal force error is smaller with fuzzy tuning than with constant gains",
            "fuzzy < constant",
            f"RMS {rms['force'][1]:.3f} N (fuzzy) vs {rms['force'][0]:.3f} N (constant)",
            "fuzzy RMS < constant RMS, after the transient",
            rms["force"][1] < rms["force"][0],
        ),
        Claim(
            4,
            "the tangential error is smaller with fuzzy tuning than with constant gains",
            "fuzzy < constant",
            f"RMS {rms['y'][1] * 1e3:.3f} mm (fuzzy) vs {rms['y'][0] * 1e3:.3f} mm (constant)",
            "fuzzy RMS < constant RMS, after the transient",
            rms["y"][1] < rms["y"][0],
        ),
    ]
