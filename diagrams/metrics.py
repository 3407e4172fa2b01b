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
