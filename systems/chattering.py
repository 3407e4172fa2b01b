"""Chattering variable Γ of a sampled signal (thesis eq. 4.1)."""

import numpy as np

from contour_tracking.systems.parameter_checks import ParameterError, raise_first, within


def accumulate_chattering(
    gamma_prev: float, u_prev: float, u: float, forgetting: float = 1.0
) -> float:
    """Γ_k = forgetting·Γ_{k−1} + |u_k − u_{k−1}| (eq. 4.1 when forgetting = 1).

    forgetting = 1 is the thesis's cumulative measure. 0 ≤ forgetting < 1 is an ablation:
    Γ then forgets old jumps geometrically and measures recent chattering.
    """
    return forgetting * gamma_prev + abs(u - u_prev)


def forgetting_errors(path: str, forgetting: float) -> list[ParameterError]:
    """The forgetting factor out of [0, 1], if it is."""
    return within(path, forgetting, 0.0, 1.0, " (1 = the thesis's cumulative Γ)")


def chattering_of_samples(samples: np.ndarray, forgetting: float = 1.0) -> np.ndarray:
    """Γ_k of eq. 4.1 after each row of `samples` (one column per signal element).

    Γ_0 = 0: the first sample has no previous one, so switching the signal on is not
    chattering; Γ_k = forgetting·Γ_{k−1} + |u_k − u_{k−1}| from k = 1, as the tuner's Γ.
    Used on the logged joint torques for thesis figures 4.6-4.7: computed from the 2 ms
    log after the run, it costs the simulation nothing (as an in-diagram LeafSystem its
    update took 6.8 µs a sample, measured alone: 0.034 s of a 10 s run).
    """
    raise_first(forgetting_errors("forgetting", forgetting))
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 2:
        raise ValueError(f"samples must be 2-D (samples × elements), got shape {samples.shape}")
    jumps = np.abs(np.diff(samples, axis=0))
    gamma = np.zeros_like(samples)
    if forgetting == 1.0:  # the thesis's cumulative Γ: a running sum of the jumps
        np.cumsum(jumps, axis=0, out=gamma[1:])
        return gamma
    for k in range(1, len(gamma)):  # eq. 4.1 with forgetting, row by row
        gamma[k] = forgetting * gamma[k - 1] + jumps[k - 1]
    return gamma
