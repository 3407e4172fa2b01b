"""Chattering variable Γ of a sampled signal (thesis eq. 4.1)."""

import math

from pydrake.systems.framework import LeafSystem


def accumulate_chattering(
    gamma_prev: float, u_prev: float, u: float, forgetting: float = 1.0
) -> float:
    """Γ_k = forgetting·Γ_{k−1} + |u_k − u_{k−1}| (eq. 4.1 when forgetting = 1).

    forgetting = 1 is the thesis's cumulative measure. 0 ≤ forgetting < 1 is an ablation:
    Γ then forgets old jumps geometrically and measures recent chattering.
    """
    return forgetting * gamma_prev + abs(u - u_prev)


def check_forgetting(forgetting: float, name: str = "forgetting") -> None:
    """Raise ValueError unless 0 ≤ forgetting ≤ 1 (NaN rejected)."""
    if not 0.0 <= forgetting <= 1.0:
        raise ValueError(
            f"{name} must be in [0, 1] (1 = the thesis's cumulative Γ), got {forgetting}"
        )


def check_period(period: float, name: str = "period") -> None:
    """Raise ValueError unless period is finite and > 0."""
    if not (period > 0.0 and math.isfinite(period)):
        raise ValueError(f"{name} must be finite and > 0 s, got {period}")


class ChatteringMonitor(LeafSystem):
    """Γ of each element of a signal, sampled every `period` (thesis eq. 4.1).

    .. pydrake_system::
        name: ChatteringMonitor
        input_ports:
        - signal
        output_ports:
        - chattering

    Used on the joint torques τ1, τ2 for thesis figures 4.6-4.7. At each sample the
    monitor adds |signal_k − signal_{k−1}| to Γ (after scaling Γ by `forgetting`). The
    previous sample before the first update is 0, i.e. the controller's output before its
    first sample, so the first update counts the jump from 0 to the first value.

    chattering comes from the discrete state only (no direct feedthrough): it holds Γ as of
    the latest sample. Units are those of the signal (N·m for torques).

    Parameters:
        size: number of elements of the signal.
        period: sampling period [s], offset 0.
        forgetting: factor on Γ_{k−1}, in [0, 1]; 1 = the thesis's cumulative Γ.
    """

    def __init__(self, *, size: int, period: float = 0.002, forgetting: float = 1.0):
        super().__init__()
        if size < 1:
            raise ValueError(f"size must be an integer >= 1, got {size}")
        check_period(period)
        check_forgetting(forgetting)
        self._size = size
        self._forgetting = forgetting
        self._signal = self.DeclareVectorInputPort("signal", size)
        self._gamma_index = self.DeclareDiscreteState(size)  # Γ per element
        self._previous_index = self.DeclareDiscreteState(size)  # signal_{k−1}, starts at 0
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareStateOutputPort("chattering", self._gamma_index)

    def _update(self, context, discrete_state):
        signal = self._signal.EvalBasicVector(context)
        gamma = context.get_discrete_state(self._gamma_index)
        previous = context.get_discrete_state(self._previous_index)
        gamma_next = discrete_state.get_mutable_vector(self._gamma_index)
        previous_next = discrete_state.get_mutable_vector(self._previous_index)
        for i in range(self._size):
            u = signal.GetAtIndex(i)
            gamma_next.SetAtIndex(
                i,
                accumulate_chattering(
                    gamma.GetAtIndex(i), previous.GetAtIndex(i), u, self._forgetting
                ),
            )
            previous_next.SetAtIndex(i, u)
