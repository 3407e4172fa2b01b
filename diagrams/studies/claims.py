"""The thesis's numbers and claims (docs/model.md §14.6), each measured on our logs and judged.

Each claim states its test in words next to the code, so the report's "holds" column is
traceable: a thesis number, our number, and the criterion that compares them.
"""

import math
from dataclasses import dataclass

import numpy as np

from contour_tracking.diagrams.metrics import (
    SETTLE_AFTER_BOUNCING,
    SETTLED_FRACTION,
    SMOOTH_GROWTH,
    TRANSIENT,
    chattering_settling_time,
    compute_metrics,
    contact_events,
    statistics_start,
    torque_smoothness,
)

# Tolerances of the judgements, each stated once.
FORCE_BAND = (7.8, 12.9)  # N, chapter 3: "the actual normal force varies between 7.8 and 12.9 N"
RANGE_TOLERANCE = 1.0  # N, on each end of FORCE_BAND
ERROR_BAND = 0.01  # m, the thesis's ±0.01 m tangential error band
TRACKED_FORCE_RMS = 0.5  # N, "achieved to a large extent": RMS error within 5 % of 10 N
STEADY_WINDOW = 2.0  # s, the end of the run over which steadiness is judged
STEADY_POSITION = 5e-4  # m, peak-to-peak of the tangential error that counts as steady
STEADY_FORCE = 0.1  # N, standard deviation of F_N that counts as steady
NAN = float("nan")  # the margin of a claim judged on an empty window


def _after_contact(seconds: float):
    def start(contact: dict) -> float | None:
        first = contact["first_contact_time"]
        return None if first is None else first + seconds

    return start


# Where the statistics window of a run starts, from its contact events: the headline
# rule first (diagrams/metrics.py), then the alternatives the report shows each verdict
# under, so a reader sees whether a verdict hangs on the window.
WINDOW_RULES = [
    (f"bouncing over + {SETTLE_AFTER_BOUNCING:g} s", statistics_start),
    ("bouncing over", lambda contact: contact["bouncing_end_time"]),
    ("first contact + 0.5 s", _after_contact(0.5)),
    ("first contact + 1 s", _after_contact(1.0)),
    ("first contact + 2 s", _after_contact(2.0)),
]
HEADLINE = WINDOW_RULES[0][1]


def window_start(logs: dict, rule=HEADLINE) -> float | None:
    """The start [s] of `logs`' statistics window under one of WINDOW_RULES."""
    return rule(contact_events(logs))


@dataclass
class Claim:
    chapter: int
    claim: str  # the thesis's words
    thesis: str  # the thesis's number
    ours: str  # our number
    criterion: str  # how the two are compared
    holds: bool
    # How far the verdict is from flipping, as a fraction of the criterion's threshold:
    # > 0 holds, < 0 fails (the tightest condition of a conjunction; NaN: no window).
    margin: float


def _below(value: float, threshold: float) -> float:
    """The margin of `value < threshold`, as a fraction of the threshold (against a zero
    threshold: ±inf, 0 at equality)."""
    if threshold == 0.0:
        return math.copysign(math.inf, -value) if value else 0.0
    return (threshold - value) / abs(threshold)


def _is_steady(logs: dict) -> tuple[bool, float, float]:
    """(steady?, tangential error peak-to-peak [m], F_N std [N]) over the last 2 s."""
    last = logs["t"] >= logs["t"][-1] - STEADY_WINDOW
    e_ptp = float(np.ptp(logs["e_s"][last]))
    f_std = float(np.std(logs["F_N"][last]))
    return e_ptp < STEADY_POSITION and f_std < STEADY_FORCE, e_ptp, f_std


def _span(stats: dict, fmt: str, unit: str, scale: float = 1.0) -> str:
    if stats["min"] is None:
        return "no samples in the window"
    return f"{stats['min'] * scale:{fmt}} to {stats['max'] * scale:{fmt}} {unit}"


def _rms(stats: dict, scale: float = 1.0) -> float:
    """The RMS (times scale), NaN for an empty window, so every comparison fails."""
    return float("nan") if stats["rms"] is None else stats["rms"] * scale


def chapter3_claims(logs: dict, rule=HEADLINE) -> list[Claim]:
    """Chapter 3's claims on the constant-gain run, its statistics window by `rule`."""
    m = compute_metrics(logs, window_start=window_start(logs, rule))
    F, e = m["normal_force"], m["tangential_position_error"]
    has_window = F["min"] is not None
    steady, e_ptp, f_std = _is_steady(logs)
    smooth = torque_smoothness(logs, m)
    early, late = smooth["torque_gamma_early"], smooth["torque_gamma_late"]
    return [
        Claim(
            3,
            "the actual normal force varies between 7.8 and 12.9 N",
            "7.8 to 12.9 N",
            _span(F, ".2f", "N"),
            f"each end within {RANGE_TOLERANCE} N",
            has_window
            and abs(F["min"] - FORCE_BAND[0]) <= RANGE_TOLERANCE
            and abs(F["max"] - FORCE_BAND[1]) <= RANGE_TOLERANCE,
            min(
                _below(abs(F["min"] - FORCE_BAND[0]), RANGE_TOLERANCE),
                _below(abs(F["max"] - FORCE_BAND[1]), RANGE_TOLERANCE),
            )
            if has_window
            else NAN,
        ),
        Claim(
            3,
            "the y error varies between −0.01 and 0.01 m",
            "−0.010 to 0.010 m",
            _span(e, ".4f", "m"),
            "inside ±0.012 m and reaching at least half of the band on both sides",
            has_window
            and max(abs(e["min"]), abs(e["max"])) <= 1.2 * ERROR_BAND
            and e["min"] <= -ERROR_BAND / 2
            and e["max"] >= ERROR_BAND / 2,
            min(
                _below(max(abs(e["min"]), abs(e["max"])), 1.2 * ERROR_BAND),
                _below(e["min"], -ERROR_BAND / 2),
                _below(-e["max"], -ERROR_BAND / 2),
            )
            if has_window
            else NAN,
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
            -min(_below(e_ptp, STEADY_POSITION), _below(f_std, STEADY_FORCE)),
        ),
        Claim(
            3,
            "the control torques are smooth",
            "smooth",
            (
                f"Γ of τ in the window {late[0]:.2f}, {late[1]:.2f} N·m "
                f"(up to it: {early[0]:.1f}, {early[1]:.1f} N·m)"
                if late is not None
                else "no samples in the window"
            ),
            f"in the window, each joint's Γ of τ grows by < {SMOOTH_GROWTH:.0%} of its "
            "growth up to it",
            smooth["smooth_torques"],
            min(_below(lt, SMOOTH_GROWTH * er) for lt, er in zip(late, early, strict=True))
            if late is not None
            else NAN,
        ),
    ]


def chapter4_claims(fuzzy: dict, constant: dict, rule=HEADLINE) -> list[Claim]:
    """Chapter 4's claims on the fuzzy run and against the constant-gain run, each run's
    statistics window by `rule`."""
    mf = compute_metrics(fuzzy, window_start=window_start(fuzzy, rule))
    mc = compute_metrics(constant, window_start=window_start(constant, rule))
    force_rms = _rms(mf["normal_force_error"])
    late = fuzzy["t"] >= 8.0
    e_ptp_late = float(np.ptp(fuzzy["e_s"][late])) if late.any() else float("nan")
    settling = chattering_settling_time(fuzzy, joint=1)
    rms = {
        name: (_rms(mc[key]), _rms(mf[key]))
        for name, key in (("force", "normal_force_error"), ("y", "tangential_position_error"))
    }
    return [
        Claim(
            4,
            "the 10 N reference is achieved to a large extent",
            "≈ 10 N",
            f"RMS force error {force_rms:.3f} N",
            f"RMS error in the window < {TRACKED_FORCE_RMS} N",
            force_rms < TRACKED_FORCE_RMS,
            _below(force_rms, TRACKED_FORCE_RMS),
        ),
        Claim(
            4,
            "the y position error goes to steady state after 8 seconds",
            "steady after 8 s",
            f"peak-to-peak over t ≥ 8 s: {e_ptp_late * 1e3:.3f} mm",
            f"peak-to-peak < {STEADY_POSITION * 1e3:g} mm",
            e_ptp_late < STEADY_POSITION,
            _below(e_ptp_late, STEADY_POSITION),
        ),
        Claim(
            4,
            "the elbow chattering at first contact dies before 0.5 seconds",
            "< 0.5 s",
            f"{settling:.3f} s after first contact",
            f"elbow Γ of τ reaches {SETTLED_FRACTION:.0%} of its final value within "
            f"{TRANSIENT:g} s",
            settling < TRANSIENT,
            _below(settling, TRANSIENT),
        ),
        Claim(
            4,
            "the normal force error is smaller with fuzzy tuning than with constant gains",
            "fuzzy < constant",
            f"RMS {rms['force'][1]:.3f} N (fuzzy) vs {rms['force'][0]:.3f} N (constant)",
            "fuzzy RMS < constant RMS, in the window",
            rms["force"][1] < rms["force"][0],
            _below(*rms["force"][::-1]),
        ),
        Claim(
            4,
            "the tangential error is smaller with fuzzy tuning than with constant gains",
            "fuzzy < constant",
            f"RMS {rms['y'][1] * 1e3:.3f} mm (fuzzy) vs {rms['y'][0] * 1e3:.3f} mm (constant)",
            "fuzzy RMS < constant RMS, in the window",
            rms["y"][1] < rms["y"][0],
            _below(*rms["y"][::-1]),
        ),
    ]


def all_claims(constant: dict, fuzzy: dict, rule=HEADLINE) -> list[Claim]:
    """The nine claims: chapter 3 on the constant-gain run, chapter 4 on the fuzzy one."""
    return chapter3_claims(constant, rule) + chapter4_claims(fuzzy, constant, rule)
