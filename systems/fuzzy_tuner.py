"""Fuzzy online tuning of the feedforward gains k_V, k_F (thesis chapter 4, eq. 4.1-4.3)."""

import copy
import math
from dataclasses import dataclass, field

from pydrake.systems.framework import BasicVector, LeafSystem

from systems.chattering import accumulate_chattering, check_forgetting, check_period


@dataclass
class MembershipCorners:
    """Corners of the trapezoids of figures 4.1-4.2, in the units of their input.

    μ_Small(x) = 1 for x ≤ small, falls linearly to 0 at x = big; μ_Big = 1 − μ_Small.
    """

    small: float
    big: float

    def validate(self, name: str = "corners") -> None:
        if not (math.isfinite(self.small) and math.isfinite(self.big)):
            raise ValueError(
                f"{name}: small and big must be finite, got ({self.small}, {self.big})"
            )
        if not self.small < self.big:
            raise ValueError(f"{name}: small ({self.small}) must be < big ({self.big})")


@dataclass
class FuzzyRules:
    """Rule strengths ΔK of Tables 4.1-4.2: magnitudes of the gain change per sample."""

    dK_SS: float = 1.0  # rule A: small E, small Γ
    dK_SB: float = 0.0  # rule B: small E, big Γ (dead zone)
    dK_BS: float = 10.0  # rule C: big E, small Γ
    dK_BB: float = 3.0  # rule D: big E, big Γ

    def validate(self) -> None:
        for name in ("dK_SS", "dK_SB", "dK_BS", "dK_BB"):
            value = getattr(self, name)
            if not (value >= 0.0 and math.isfinite(value)):
                raise ValueError(
                    f"rules.{name} must be finite and >= 0 (a magnitude), got {value}"
                )


@dataclass
class CumulativeChattering:
    """Γ_k = Γ_{k−1} + |U_k − U_{k−1}|, as the thesis writes eq. 4.1: Γ can only grow."""


@dataclass
class ForgettingChattering:
    """Γ_k = factor·Γ_{k−1} + |U_k − U_{k−1}|: with 0 ≤ factor < 1, Γ measures recent
    chattering (a memory of about T / (1 − factor) seconds) rather than all of it."""

    factor: float = 0.999  # per 2 ms sample: a 2 s memory


@dataclass
class FuzzyTunerParameters:
    """Section 4, Tables 4.1-4.3 and figure 4.8."""

    learning_rate: float = 1e-4  # λ of eq. 4.2, gain units per unit ΔK
    gamma_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(3.0, 200.0)
    )  # N (Γ of U_PID)
    force_error_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(0.1, 1.0)
    )  # N, |e_F|
    position_error_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(0.1, 1.0)
    )  # m, |e_s|
    rules: FuzzyRules = field(default_factory=FuzzyRules)
    initial_gains: list[float] = field(default_factory=lambda: [1.0, 1.0])  # (k_V, k_F)
    period: float = 0.002  # s, sampling period
    chattering: CumulativeChattering | ForgettingChattering = field(
        default_factory=CumulativeChattering
    )

    def validate(self) -> None:
        """Raise ValueError naming the first field outside its allowed range."""
        self.gamma_corners.validate("gamma_corners")
        self.force_error_corners.validate("force_error_corners")
        self.position_error_corners.validate("position_error_corners")
        self.rules.validate()
        if not (self.learning_rate >= 0.0 and math.isfinite(self.learning_rate)):
            raise ValueError(f"learning_rate must be finite and >= 0, got {self.learning_rate}")
        check_period(self.period, "period")
        if isinstance(self.chattering, ForgettingChattering):
            check_forgetting(self.chattering.factor, "chattering.factor")
        if len(self.initial_gains) != 2 or not all(map(math.isfinite, self.initial_gains)):
            raise ValueError(
                f"initial_gains must be two finite numbers (k_V, k_F), got {self.initial_gains}"
            )


def mu_small(x: float, corners: MembershipCorners) -> float:
    """μ_Small: 1 up to corners.small, linear down to 0 at corners.big (figures 4.1-4.2)."""
    if x <= corners.small:
        return 1.0
    if x >= corners.big:
        return 0.0
    return (corners.big - x) / (corners.big - corners.small)


def mu_big(x: float, corners: MembershipCorners) -> float:
    """μ_Big = 1 − μ_Small."""
    return 1.0 - mu_small(x, corners)


def fuzzy_gain_change(
    abs_error: float,
    gamma: float,
    error_corners: MembershipCorners,
    gamma_corners: MembershipCorners,
    rules: FuzzyRules,
) -> float:
    """ΔK of eq. 4.3: the rule strengths averaged with weights μ_E·μ_Γ.

    Rule B is kept in the numerator (the thesis leaves it out; no difference while it is 0).
    The denominator is (μ_SmallE + μ_BigE)·(μ_SmallΓ + μ_BigΓ) = 1, kept as written.
    """
    e_small = mu_small(abs_error, error_corners)
    e_big = 1.0 - e_small
    g_small = mu_small(gamma, gamma_corners)
    g_big = 1.0 - g_small
    w_A, w_B = e_small * g_small, e_small * g_big
    w_C, w_D = e_big * g_small, e_big * g_big
    numerator = w_A * rules.dK_SS + w_B * rules.dK_SB + w_C * rules.dK_BS + w_D * rules.dK_BB
    return numerator / (w_A + w_B + w_C + w_D)


def _sgn(x: float) -> float:
    """Sign function of eq. 4.2, sgn(0) = 0."""
    return float((x > 0.0) - (x < 0.0))


class FuzzyFeedforwardTuner(LeafSystem):
    """Online fuzzy tuning of the feedforward gains k_V, k_F (thesis eq. 4.1-4.3).

    .. pydrake_system::
        name: FuzzyFeedforwardTuner
        input_ports:
        - u_pid
        - tracking_errors
        output_ports:
        - feedforward_gains
        - chattering

    u_pid is [U_PID_V, U_PID_F] [N]; tracking_errors is [e_V (m/s), e_F (N), e_s (m)], of
    which the tuner uses the normal force error e_F and the tangential position error e_s.
    feedforward_gains is [k_V, k_F]; chattering is [Γ1, Γ2] [N], Γ1 from U_PID_F and Γ2
    from U_PID_V. Both outputs come from the discrete state only (no direct feedthrough),
    so the tuner can close the loop with the hybrid controller.

    Discrete state, three groups: [Γ1, Γ2], [k_V, k_F], and the previous sample
    [U_PID_V, U_PID_F] (0 before the first update). Periodic update at params.period,
    offset 0.
    """

    def __init__(self, *, params: FuzzyTunerParameters | None = None):
        super().__init__()
        params = copy.deepcopy(params or FuzzyTunerParameters())  # immune to later edits
        params.validate()
        self._params = params
        chattering = params.chattering
        self._forgetting = (
            chattering.factor if isinstance(chattering, ForgettingChattering) else 1.0
        )
        self._u_pid = self.DeclareVectorInputPort("u_pid", 2)
        self._tracking_errors = self.DeclareVectorInputPort("tracking_errors", 3)
        self._gamma_index = self.DeclareDiscreteState(2)
        self._gains_index = self.DeclareDiscreteState(BasicVector(list(params.initial_gains)))
        self._u_pid_previous_index = self.DeclareDiscreteState(2)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._update)
        self.DeclareStateOutputPort("feedforward_gains", self._gains_index)
        self.DeclareStateOutputPort("chattering", self._gamma_index)

    def _update(self, context, discrete_state):
        # Runs every sample: Python floats (tolist) and set_value of lists, 10.0 µs per
        # update against 10.9 µs element-wise with GetAtIndex / SetAtIndex (measured alone).
        p = self._params
        U_PID_V, U_PID_F = self._u_pid.Eval(context).tolist()
        _, e_F, e_s = self._tracking_errors.Eval(context).tolist()
        state = context.get_discrete_state()
        gamma_1, gamma_2 = state.get_value(self._gamma_index).tolist()
        k_V, k_F = state.get_value(self._gains_index).tolist()
        U_V_prev, U_F_prev = state.get_value(self._u_pid_previous_index).tolist()

        # eq. 4.1: Γ1 from U_PID_F, Γ2 from U_PID_V.
        gamma_1 = accumulate_chattering(gamma_1, U_F_prev, U_PID_F, self._forgetting)
        gamma_2 = accumulate_chattering(gamma_2, U_V_prev, U_PID_V, self._forgetting)

        # eq. 4.2, K(k) = K(k−1) + λ·ΔK(k−1)·sgn(e). The inputs seen at sample k are the
        # controller's state outputs, computed at its sample k−1: U_PID and e are both
        # index k−1 here. ΔK(k−1) therefore takes Γ *after* this sample's accumulation,
        # Γ_{k−1} = Γ_{k−2} + |U_PID,k−1 − U_PID,k−2|, the same index as e; the Γ before
        # it would lag e by one more sample.
        dK_F = fuzzy_gain_change(
            abs(e_F), gamma_1, p.force_error_corners, p.gamma_corners, p.rules
        )
        dK_V = fuzzy_gain_change(
            abs(e_s), gamma_2, p.position_error_corners, p.gamma_corners, p.rules
        )
        k_V += p.learning_rate * dK_V * _sgn(e_s)
        k_F += p.learning_rate * dK_F * _sgn(e_F)

        discrete_state.set_value(self._gamma_index, [gamma_1, gamma_2])
        discrete_state.set_value(self._gains_index, [k_V, k_F])
        discrete_state.set_value(self._u_pid_previous_index, [U_PID_V, U_PID_F])
