"""Numbers that summarise a run: contact, force and tangential tracking errors."""

import numpy as np

TRANSIENT = 0.5  # s after first contact left out of the error statistics; the thesis
# reads the first-contact chattering as dying "before 0.5 seconds" (figure 4.5).


def first_contact_time(logs: dict[str, np.ndarray]) -> float | None:
    """Time [s] of the first logged sample with a positive normal force, or None."""
    touching = np.flatnonzero(logs["F_N"] > 0.0)
    return float(logs["t"][touching[0]]) if touching.size else None


def _stats(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {"min": None, "max": None, "rms": None}
    return {
        "min": float(values.min()),
        "max": float(values.max()),
        "rms": float(np.sqrt(np.mean(values**2))),
    }


def compute_metrics(logs: dict[str, np.ndarray], transient: float = TRANSIENT) -> dict:
    """First contact, then errors over [first contact + transient, end of the log].

    normal_force_error is F_ref − F_N [N]; tangential_position_error is the reference
    minus the actual tool-tip position along the wall [m] (y_ref − y for the thesis).
    """
    t = logs["t"]
    contact = first_contact_time(logs)
    window_start = (contact if contact is not None else t[-1]) + transient
    window = t >= window_start
    return {
        "first_contact_time": contact,
        "window": [float(window_start), float(t[-1])],
        "normal_force": _stats(logs["F_N"][window]),
        "normal_force_error": _stats((logs["F_ref"] - logs["F_N"])[window]),
        "tangential_position_error": _stats(logs["e_s"][window]),
    }


STABLE_FORCE_STD = 1.0  # N, F_N's standard deviation over the last STABILITY_TAIL: below
# it the force loop has settled; above it the run ends in a limit cycle.
STABILITY_TAIL = 2.0  # s, the end of the log over which that deviation is taken


def stability(logs: dict[str, np.ndarray], metrics: dict, diverged: bool = False) -> dict:
    """Whether a run keeps a settled contact: the criterion shared by the derivative
    study and the calibration's admissibility rule.

    lost_contact: the tool never touches the wall, the metrics window (after the
    first-contact transient) holds no sample, or F_N drops to 0 somewhere in it.
    force_std_last_2s: F_N's standard deviation [N] over the last STABILITY_TAIL of the
    log. stable: not diverged, no lost contact, and that deviation below STABLE_FORCE_STD.
    `metrics` is compute_metrics(logs); `diverged` whether the run stopped early.
    """
    t, F_N = logs["t"], logs["F_N"]
    after = t >= metrics["window"][0]
    lost_contact = (
        metrics["first_contact_time"] is None
        or not bool(np.any(after))
        or bool(np.any(F_N[after] <= 0.0))
    )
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
    gamma, after = logs["gamma_tau"], np.flatnonzero(logs["t"] >= metrics["window"][0])
    if not after.size:
        return {"torque_gamma_early": None, "torque_gamma_late": None, "smooth_torques": False}
    early, late = gamma[after[0]] - gamma[0], gamma[-1] - gamma[after[0]]
    return {
        "torque_gamma_early": early.tolist(),
        "torque_gamma_late": late.tolist(),
        "smooth_torques": bool(np.all(late < SMOOTH_GROWTH * early)),
    }
