"""Numbers that summarise a run: contact events and status, force and tangential
tracking errors, torque saturation; and ROW, the flat row every table uses."""

from dataclasses import dataclass

import numpy as np

from contour_tracking.diagrams.loop import velocity_estimate_error
from contour_tracking.systems.scara_arm import ArmParameters

# The motors' capacities [N·m] where a caller gives none: the thesis arm's (Table 3.1.1).
THESIS_TORQUE_LIMITS = (ArmParameters().tau1_max, ArmParameters().tau2_max)

# The first-contact bouncing ends at the landing that begins the first contact lasting at
# least SETTLED_CONTACT (the thesis runs bounce 4 times, each contact 14-30 ms long; the
# contact after the last landing holds for the rest of the run).
SETTLED_CONTACT = 0.1  # s
# The error statistics start this long after the bouncing ends: the impact's ringing of
# F_N has decayed to within 0.5 N of its trend by then in the thesis runs (1e5 N/m) and
# on a 3e5 N/m wall.
SETTLE_AFTER_BOUNCING = 0.2  # s
TRANSIENT = 0.5  # s after first contact: the thesis's "chattering dies before 0.5 s"
# (figure 4.5), which keeps this definition in claims.py

# The settling band and how long F_N must stay in it (transient_metrics).
SETTLING_BAND = 0.05  # of ref_n
SETTLING_HOLD = 0.2  # s

STATUSES = ("ok", "never_touched", "lost_contact", "diverged")


def first_contact_time(logs: dict[str, np.ndarray]) -> float | None:
    """Time [s] of the first logged sample with a positive normal force, or None."""
    touching = np.flatnonzero(logs["F_N"] > 0.0)
    return float(logs["t"][touching[0]]) if touching.size else None


def contact_events(logs: dict[str, np.ndarray]) -> dict:
    """Contact from the logged F_N (touching while F_N > 0), after first contact.

    first_contact_time [s]; lift_offs: contact → no contact transitions after it (a run
    that ends off the wall counts its last one); time_off_wall [s]: samples off the wall
    after it, times the sample period; bouncing_end_time [s]: the landing that begins
    the first contact lasting SETTLED_CONTACT (None: the bouncing never ends);
    impact_peak_force [N]: the largest F_N from first contact to the end of the bouncing
    plus SETTLE_AFTER_BOUNCING (to the end of the log if it never ends);
    lift_offs_after_bouncing: lift-offs after bouncing_end_time.
    """
    t, touching = logs["t"], logs["F_N"] > 0.0
    first = np.flatnonzero(touching)
    none = {
        "first_contact_time": None,
        "lift_offs": 0,
        "time_off_wall": 0.0,
        "bouncing_end_time": None,
        "impact_peak_force": None,
        "lift_offs_after_bouncing": 0,
    }
    if not first.size:
        return none
    i0 = int(first[0])
    after = touching[i0:]
    edges = np.diff(after.astype(np.int8))
    landings = i0 + np.concatenate([[0], np.flatnonzero(edges == 1) + 1])
    lift_off_indices = i0 + np.flatnonzero(edges == -1) + 1
    # Each contact runs from a landing to the next lift-off (or the end of the log).
    contact_ends = np.concatenate([lift_off_indices, [t.size]])[: landings.size]
    period = float(t[1] - t[0]) if t.size > 1 else 0.0
    durations = (contact_ends - landings) * period
    settled = np.flatnonzero(durations >= SETTLED_CONTACT - 1e-9)
    end = float(t[landings[settled[0]]]) if settled.size else None
    peak_until = t[-1] if end is None else end + SETTLE_AFTER_BOUNCING
    in_impact = (t >= t[i0]) & (t <= peak_until + 1e-12)
    return {
        "first_contact_time": float(t[i0]),
        "lift_offs": int(lift_off_indices.size),
        "time_off_wall": float(np.count_nonzero(~after) * period),
        "bouncing_end_time": end,
        "impact_peak_force": float(logs["F_N"][in_impact].max()),
        "lift_offs_after_bouncing": (
            0 if end is None else int(np.count_nonzero(t[lift_off_indices] > end))
        ),
    }


def transient_metrics(logs: dict[str, np.ndarray], contact: dict) -> dict:
    """The first contact's transient (docs/model.md §18.3).

    settling_time [s]: from first contact to the first sample from which F_N stays
    within ±SETTLING_BAND·ref_n of ref_n (the log's F_ref) for SETTLING_HOLD; None if
    it never does. contact_normal_speed [m/s]: the largest speed of the tip along the
    normal, |ṗ·n|, over the impact peak's window (first contact to the end of the
    bouncing plus SETTLE_AFTER_BOUNCING): the speed of the arrival or of a rebound.
    """
    t0 = contact["first_contact_time"]
    if t0 is None:
        return {"settling_time": None, "contact_normal_speed": None}
    t, F_N, F_ref = logs["t"], logs["F_N"], logs["F_ref"]
    end = contact["bouncing_end_time"]
    until = t[-1] if end is None else end + SETTLE_AFTER_BOUNCING
    in_impact = (t >= t0) & (t <= until + 1e-12)
    inside = np.abs(F_N - F_ref) <= SETTLING_BAND * np.abs(F_ref)
    period = float(t[1] - t[0]) if t.size > 1 else 0.0
    hold = round(SETTLING_HOLD / period) + 1 if period else 1  # samples spanning the hold
    # Runs of samples inside the band: the first, after first contact, spanning `hold`.
    after = np.flatnonzero(t >= t0)[0]
    run, settled = 0, None
    for i in range(after, t.size):
        run = run + 1 if inside[i] else 0
        if run == hold:
            settled = i - hold + 1
            break
    return {
        "settling_time": None if settled is None else float(t[settled] - t0),
        "contact_normal_speed": float(np.abs(logs["v_n"][in_impact]).max()),
    }


def statistics_start(contact: dict) -> float | None:
    """Where the error statistics start [s]: SETTLE_AFTER_BOUNCING after the bouncing ends."""
    end = contact["bouncing_end_time"]
    return None if end is None else end + SETTLE_AFTER_BOUNCING


def contact_status(contact: dict, diverged: bool = False) -> str:
    """One of STATUSES: diverged (the run stopped early), never_touched, lost_contact (the
    bouncing never ends, or the tool leaves the wall after it), else ok."""
    if diverged:
        return "diverged"
    if contact["first_contact_time"] is None:
        return "never_touched"
    if contact["bouncing_end_time"] is None or contact["lift_offs_after_bouncing"] > 0:
        return "lost_contact"
    return "ok"


def statistics_note(
    contact: dict, window_start: float | None, samples: int, diverged: bool = False
) -> str | None:
    """Why a run's error statistics are empty (None when its window holds `samples` > 0):
    it never touched the wall, its first-contact bouncing never ends (no window), or its
    log ends before the window starts."""
    if samples:
        return None
    if contact["first_contact_time"] is None:
        return "never touched the wall"
    if window_start is None:
        return "the first-contact bouncing never ends"
    if diverged:
        return f"the run diverged before the statistics window (from {window_start:.3f} s)"
    return f"no samples in the statistics window (from {window_start:.3f} s)"


def _stats(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {"min": None, "max": None, "rms": None}
    return {
        "min": float(values.min()),
        "max": float(values.max()),
        "rms": float(np.sqrt(np.mean(values**2))),
    }


def torque_saturation(logs: dict[str, np.ndarray], limits=THESIS_TORQUE_LIMITS) -> list[float]:
    """Per joint, the fraction of samples whose command |tau_cmd (+ tau_ff)| exceeds the
    motors' capacity `limits` [N·m]: what the motors clamp. Not tau ≠ tau_cmd,
    which a computation delay or an actuator's lag makes differ too (docs/model.md §21)."""
    if not logs["t"].size:
        return [0.0] * logs["tau_cmd"].shape[1]
    command = logs["tau_cmd"] + logs["tau_ff"] if "tau_ff" in logs else logs["tau_cmd"]
    return np.mean(np.abs(command) > np.asarray(limits), axis=0).tolist()


def compute_metrics(
    logs: dict[str, np.ndarray],
    window_start: float | None = None,
    diverged: bool = False,
    torque_limits=THESIS_TORQUE_LIMITS,
) -> dict:
    """Contact events, the run's status, and the errors over [window_start, end of log]:
    the keys docs/model.md §14 lists, in its order.

    window_start defaults to statistics_start (after the first-contact bouncing); a run
    whose bouncing never ends has an empty window. normal_force_error is F_ref − F_N
    [N]; tangential_position_error is e_s = s_ref − s [m] (y_ref − y on the thesis
    wall). Over an empty window every statistic is None and statistics_note says why
    (None when there are statistics). torque_saturation: per joint, the fraction of
    samples whose command exceeds `torque_limits` (the motors' capacities,
    SimulationResult.torque_limits; the thesis arm's by default). With an estimated
    frame, normal_angle_error [deg]: from the contour's normal at the tip to the
    controller's n̂, over the window.
    """
    t = logs["t"]
    contact = contact_events(logs)
    if window_start is None:
        window_start = statistics_start(contact)
    end = float(t[-1]) if t.size else 0.0
    window = t >= window_start if window_start is not None else np.zeros(t.shape, bool)
    metrics = {
        "status": contact_status(contact, diverged),
        **contact,
        **transient_metrics(logs, contact),
        "window": [None if window_start is None else float(window_start), end],
        "normal_force": _stats(logs["F_N"][window]),
        "normal_force_error": _stats((logs["F_ref"] - logs["F_N"])[window]),
        "tangential_position_error": _stats(logs["e_s"][window]),
        "statistics_note": statistics_note(
            contact, window_start, int(np.count_nonzero(window)), diverged
        ),
        "torque_saturation": torque_saturation(logs, torque_limits),
    }
    metrics.update(torque_effort(logs, window))
    if "qdot_measured" in logs:  # the controller's q̇ estimate, whole run, per joint
        metrics["velocity_estimate_error_rms"] = velocity_estimate_error(logs)
    if "normal_angle_error" in logs:
        angle = logs["normal_angle_error"][window]
        largest = float(np.abs(angle).max()) if angle.size else None
        metrics["normal_angle_error"] = {**_stats(angle), "max_abs": largest}
    return metrics


def torque_effort(logs: dict[str, np.ndarray], window: np.ndarray) -> dict:
    """Over the window, from the applied torque τ: torque_chattering [N·m], Γ of τ's
    growth there, Σ |τ_k − τ_{k−1}| (eq. 4.1, both joints summed); torque_effort
    [N²·m²·s], Σ_k (τ1² + τ2²)·T. None for an empty window or a log without τ."""
    samples = np.flatnonzero(window)
    if samples.size == 0 or "tau" not in logs:
        return {"torque_chattering": None, "torque_effort": None}
    tau = logs["tau"][samples]
    period = float(logs["t"][1] - logs["t"][0])
    return {
        "torque_chattering": float(np.abs(np.diff(tau, axis=0)).sum()),
        "torque_effort": float(np.sum(tau**2) * period),
    }


STABLE_FORCE_STD = 1.0  # N, F_N's standard deviation over the last STABILITY_TAIL: below
# it the force loop has settled; above it the run ends in a limit cycle.
STABILITY_TAIL = 2.0  # s, the end of the log over which that deviation is taken


def stability(logs: dict[str, np.ndarray], metrics: dict, diverged: bool = False) -> dict:
    """Whether a run keeps a settled contact: the criterion shared by the derivative
    study and the calibration's admissibility rule.

    lost_contact: the tool never touches the wall, its first-contact bouncing never
    ends, or it leaves the wall after that (metrics["status"] is never_touched or
    lost_contact). force_std_last_2s: F_N's standard deviation [N] over the last
    STABILITY_TAIL of the log. stable: not diverged, no lost contact, and that deviation
    below STABLE_FORCE_STD. `metrics` is compute_metrics(logs); `diverged` whether the
    run stopped early.
    """
    t, F_N = logs["t"], logs["F_N"]
    lost_contact = contact_status(metrics) in ("never_touched", "lost_contact")
    force_std = float(np.std(F_N[t >= t[-1] - STABILITY_TAIL])) if t.size else 0.0
    return {
        "lost_contact": lost_contact,
        "force_std_last_2s": force_std,
        "stable": not diverged and not lost_contact and force_std < STABLE_FORCE_STD,
    }


SMOOTH_GROWTH = 0.1  # torques are smooth when Γ of τ grows after the transient by less
# than this fraction of its growth up to the end of the transient


def torque_smoothness(logs: dict[str, np.ndarray], metrics: dict) -> dict:
    """Thesis chapter 3's "the control torques are smooth", measured with eq. 4.1 on τ.

    torque_gamma_early / _late: how much each joint's Γ of τ grows up to the end of the
    first-contact transient and after it [N·m]; smooth_torques: the late growth is below
    SMOOTH_GROWTH times the early one for both joints (chattering confined to the impact).
    """
    start = metrics["window"][0]
    after = np.flatnonzero(logs["t"] >= start) if start is not None else np.array([], int)
    gamma = logs["gamma_tau"]
    if not after.size:
        return {"torque_gamma_early": None, "torque_gamma_late": None, "smooth_torques": False}
    early, late = gamma[after[0]] - gamma[0], gamma[-1] - gamma[after[0]]
    return {
        "torque_gamma_early": early.tolist(),
        "torque_gamma_late": late.tolist(),
        "smooth_torques": bool(np.all(late < SMOOTH_GROWTH * early)),
    }


# ---------------------------------------------------------------------------------------
# The row: one flat name per number, its unit in the name. metrics.json (`row`), the CLI
# summary and every study's CSV and markdown table use these names and no others.


@dataclass(frozen=True)
class Column:
    name: str  # e.g. "F_N_min [N]": the unit in brackets, none for a count or a word
    meaning: str  # what it is, for axis labels and the tables' notes
    path: tuple = ()  # where compute_metrics keeps it (empty: not from compute_metrics)
    optional: bool = False  # None where a run has no such quantity (e.g. a known frame)


ROW = (
    Column("status", "ok, never_touched, lost_contact or diverged", ("status",)),
    Column("first_contact [s]", "first contact", ("first_contact_time",)),
    Column("lift_offs", "lift-offs after first contact", ("lift_offs",)),
    Column("time_off_wall [s]", "time off the wall after first contact", ("time_off_wall",)),
    Column("bouncing_end [s]", "end of the first-contact bouncing", ("bouncing_end_time",)),
    Column("impact_peak [N]", "impact peak force", ("impact_peak_force",)),
    Column(
        "settling_time [s]",
        "first contact until F_N stays within ±5 % of ref_n for 0.2 s",
        ("settling_time",),
    ),
    Column(
        "contact_normal_speed [m/s]",
        "peak normal speed of the tip at contact",
        ("contact_normal_speed",),
    ),
    Column("window_start [s]", "start of the statistics window", ("window", 0)),
    Column(
        "force_error_rms [N]", "RMS normal-force error F_ref − F_N", ("normal_force_error", "rms")
    ),
    Column("F_N_min [N]", "minimum normal force", ("normal_force", "min")),
    Column("F_N_max [N]", "maximum normal force", ("normal_force", "max")),
    Column(
        "tangential_error_rms [m]",
        "RMS tangential position error",
        ("tangential_position_error", "rms"),
    ),
    Column(
        "tangential_error_min [m]",
        "minimum tangential position error",
        ("tangential_position_error", "min"),
    ),
    Column(
        "tangential_error_max [m]",
        "maximum tangential position error",
        ("tangential_position_error", "max"),
    ),
    Column(
        "normal_angle_error_rms [deg]",
        "RMS normal-angle error ∠(n, n̂)",
        ("normal_angle_error", "rms"),
        optional=True,
    ),
    Column(
        "normal_angle_error_max [deg]",
        "largest normal-angle error |∠(n, n̂)|",
        ("normal_angle_error", "max_abs"),
        optional=True,
    ),
)
# Beside the row where a study compares controllers (the benchmark).
EFFORT_ROW = (
    Column(
        "torque_chattering [N·m]",
        "growth of Γ of τ over the window, both joints (eq. 4.1)",
        ("torque_chattering",),
    ),
    Column("torque_effort [N²·m²·s]", "Σ τ²·Δt over the window, both joints", ("torque_effort",)),
)
WALL_TIME = "wall_time [s]"  # simulation only (SimulationResult.wall_time): after ROW
# Beside the row where a study judges stability (stability(), the derivative study and
# the calibration).
STABILITY_ROW = (
    Column("F_N_std_last_2s [N]", "F_N's standard deviation, last 2 s", ("force_std_last_2s",)),
    Column("stable", "settled contact (stability())", ("stable",)),
)


def _at(value, column: Column):
    for key in column.path:
        if column.optional and key not in value:
            return None
        value = value[key]
    return value


def metrics_row(metrics: dict, columns=ROW) -> dict:
    """compute_metrics' numbers (or stability's, with columns=STABILITY_ROW) as one flat
    row named by `columns`."""
    return {c.name: _at(metrics, c) for c in columns}
