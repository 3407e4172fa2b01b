"""Fuzzy online tuning of the feedforward gains k_V, k_F (thesis chapter 4, eq. 4.1-4.3)."""

import copy
from dataclasses import dataclass, field

from pydrake.systems.framework import BasicVector, LeafSystem

from contour_tracking.systems.chattering import accumulate_chattering, forgetting_errors
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    finite,
    non_negative,
    one_of,
    pair,
    positive,
    raise_first,
)
from contour_tracking.systems.port_layout import STACKED_INPUT, Layout


@dataclass
class MembershipCorners(Checked):
    """Corners of the trapezoids of figures 4.1-4.2, in the units of their input.

    μ_Small(x) = 1 for x ≤ small, falls linearly to 0 at x = big; μ_Big = 1 − μ_Small.
    """

    small: float  # [its input's] μ_Small = 1 up to here
    big: float  # [its input's] μ_Small falls to 0 here, μ_Big = 1 from here

    def errors(self, path: str) -> list[ParameterError]:
        errors = [*finite(f"{path}.small", self.small), *finite(f"{path}.big", self.big)]
        if not errors and not self.small < self.big:
            allowed = f"< {path}.big = {self.big!r}"
            errors.append(ParameterError(f"{path}.small", self.small, allowed))
        return errors


@dataclass
class FuzzyRules(Checked):
    """Rule strengths ΔK of Tables 4.1-4.2: magnitudes of the gain change per sample."""

    dK_SS: float = 1.0  # [–] ΔK of rule A: small E, small Γ
    dK_SB: float = 0.0  # [–] ΔK of rule B: small E, big Γ (dead zone)
    dK_BS: float = 10.0  # [–] ΔK of rule C: big E, small Γ
    dK_BB: float = 3.0  # [–] ΔK of rule D: big E, big Γ

    def errors(self, path: str) -> list[ParameterError]:
        return [
            error
            for name in ("dK_SS", "dK_SB", "dK_BS", "dK_BB")
            for error in non_negative(f"{path}.{name}", getattr(self, name), note=" (a magnitude)")
        ]


@dataclass
class CumulativeChattering(Checked):
    """Γ_k = Γ_{k−1} + |U_k − U_{k−1}|, as the thesis writes eq. 4.1: Γ can only grow."""

    def errors(self, path: str) -> list[ParameterError]:
        return []  # no fields


@dataclass
class ForgettingChattering(Checked):
    """Γ_k = factor·Γ_{k−1} + |U_k − U_{k−1}|: with 0 ≤ factor < 1, Γ measures recent
    chattering (a memory of about T / (1 − factor) seconds) rather than all of it."""

    factor: float = 0.999  # [–] Γ's forgetting per 2 ms sample: a 2 s memory

    def errors(self, path: str) -> list[ParameterError]:
        return forgetting_errors(f"{path}.factor", self.factor)


VELOCITY_GAIN_ERRORS = ("position", "velocity")


@dataclass
class FuzzyTunerParameters(Checked):
    """Section 4, Tables 4.1-4.3 and figure 4.8."""

    learning_rate: float = 1e-4  # [gain units per unit ΔK] λ of eq. 4.2
    gamma_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(3.0, 200.0)
    )  # N (Γ of U_PID)
    force_error_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(0.1, 1.0)
    )  # N, |e_F|
    position_error_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(0.1, 1.0)
    )  # m, |e_s|
    velocity_error_corners: MembershipCorners = field(
        default_factory=lambda: MembershipCorners(0.1, 1.0)
    )  # m/s, |e_V| (used when velocity_gain_error is "velocity")
    # The error that tunes k_V. The thesis says both "the y-directional position error"
    # (section 4) and "tangential velocity errors": "position" (e_s) is the default,
    # "velocity" (e_V) the other reading.
    velocity_gain_error: str = "position"  # [–] "position" or "velocity"
    # the ΔK of the four rules A–D (Tables 4.1-4.2)
    rules: FuzzyRules = field(default_factory=FuzzyRules)
    # [N·s/m, N/N] (k_V, k_F) at the start
    initial_gains: list[float] = field(default_factory=lambda: [1.0, 1.0])
    # Γ of eq. 4.1: cumulative (the thesis's) or with a forgetting factor.
    chattering: CumulativeChattering | ForgettingChattering = field(
        default_factory=CumulativeChattering
    )

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *non_negative(f"{path}.learning_rate", self.learning_rate),
            *self.gamma_corners.errors(f"{path}.gamma_corners"),
            *self.force_error_corners.errors(f"{path}.force_error_corners"),
            *self.position_error_corners.errors(f"{path}.position_error_corners"),
            *self.velocity_error_corners.errors(f"{path}.velocity_error_corners"),
            *one_of(f"{path}.velocity_gain_error", self.velocity_gain_error, VELOCITY_GAIN_ERRORS),
            *self.rules.errors(f"{path}.rules"),
            *pair(f"{path}.initial_gains", self.initial_gains, "(k_V, k_F)"),
            *self.chattering.errors(f"{path}.chattering"),
        ]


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


# Layout of the tuner's one discrete state vector, after its update at sample k.
STATE_LAYOUT = Layout(
    (
        ("chattering", 2),  # Γ1, Γ2 at sample k − 1 [N]
        ("feedforward_gains", 2),  # k_V, k_F of sample k: the ones the controller applied
        ("u_pid_previous", 2),  # U_PID_V, U_PID_F of sample k − 1 [N]
        ("samples_seen", 1),  # controller samples seen on the inputs, capped at 2 (0 before t_1)
    )
)
_SEEN = STATE_LAYOUT.slice("samples_seen").start


class FuzzyFeedforwardTuner(LeafSystem):
    """Online fuzzy tuning of the feedforward gains k_V, k_F (thesis eq. 4.1-4.3).

    .. pydrake_system::
        name: FuzzyFeedforwardTuner
        input_ports:
        - inputs
        output_ports:
        - next_state
        - tuner_state

    One stacked input, `input_layout` (u_pid, tracking_errors), and one stacked output,
    next_state, the state after this sample's update (STATE_LAYOUT); in a diagram it
    sits inside NamedPorts (systems/port_layout.py), whose ports carry the names: the
    inputs u_pid and tracking_errors, the outputs feedforward_gains and chattering
    (slices of next_state) and tuner_state.
    u_pid is [U_PID_V, U_PID_F] [N]; tracking_errors is [e_V (m/s), e_F (N), e_s (m)]:
    the hybrid controller's state outputs, so at the sample instant t_k, before the
    updates, they hold its sample k − 1. The tuner uses e_F and, for k_V, e_s (or e_V,
    see FuzzyTunerParameters.velocity_gain_error).

    Sample convention (eq. 4.2 with one sample of lag): the gain the controller applies
    at sample k is K(k) = K(k−1) + λ·ΔK(k−1)·sgn(e(k−1)), ΔK(k−1) from |e(k−1)| and
    Γ(k−1), where (eq. 4.1) Γ(0) = 0 and Γ(j) = Γ(j−1) + |U_PID(j) − U_PID(j−1)| for
    j ≥ 1: switching the controller on is not chattering. K(0) = initial_gains.
    Drake applies every update at t_k from the state before t_k, so the controller cannot
    read K(k) from the tuner's state; instead feedforward_gains is computed at t_k from
    the tuner's state (K(k−1), Γ(k−2), U_PID(k−2)) and its inputs (sample k − 1):
    direct feedthrough from u_pid and tracking_errors, with no algebraic loop because
    the controller's outputs are its state. chattering is Γ(k−1), the Γ that K(k) used.
    Between t_k and t_{k+1} both outputs already show the next sample's values (K(k+1),
    Γ(k)). The periodic update (`period`, offset 0) stores the same step.

    Discrete state, one vector, STATE_LAYOUT: [Γ1, Γ2, k_V, k_F, U_PID_V, U_PID_F,
    samples seen]; Γ1 is from U_PID_F, Γ2 from U_PID_V. tuner_state outputs it as it
    is: after the update at sample k it holds Γ(k−1) and K(k).
    """

    def __init__(self, *, params: FuzzyTunerParameters | None = None, period: float = 0.002):
        """period [s]: the controller's sample period (build passes controller.period),
        so each update sees exactly one new controller sample."""
        super().__init__()
        params = copy.deepcopy(params or FuzzyTunerParameters())  # immune to later edits
        params.validate()
        raise_first(positive("period", period, "s"))
        self._params = params
        chattering = params.chattering
        self._forgetting = (
            chattering.factor if isinstance(chattering, ForgettingChattering) else 1.0
        )
        self._velocity_error = params.velocity_gain_error == "velocity"
        self._k_V_corners = (
            params.velocity_error_corners
            if self._velocity_error
            else params.position_error_corners
        )
        self.input_layout = Layout((("u_pid", 2), ("tracking_errors", 3)))
        self._inputs = self.DeclareVectorInputPort(STACKED_INPUT, self.input_layout.size)
        initial = [0.0, 0.0, *params.initial_gains, 0.0, 0.0, 0.0]  # STATE_LAYOUT
        self._state_index = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        # The step, computed once per sample: when the controller's update reads
        # feedforward_gains at t_k; the tuner's update then reads the same output, which
        # Drake has cached (one Python call a sample for both, not two).
        self._next_state = self.DeclareVectorOutputPort(
            "next_state",
            STATE_LAYOUT.size,
            lambda context, out: out.SetFromVector(
                self._next(context.get_discrete_state_vector().get_value().tolist(), context)
            ),
            # It reads the state and the inputs, not the time: a new integrator stage
            # does not invalidate it (the default, every source, would at each stage).
            prerequisites_of_calc={self.xd_ticket(), self.all_input_ports_ticket()},
        )
        shown = ("feedforward_gains", "chattering")
        self.split_outputs = {"next_state": (STATE_LAYOUT, shown)}
        # The state itself, for a logger: read in C++, no Python call per sample.
        self.DeclareStateOutputPort("tuner_state", self._state_index)

    def _next(self, state: list[float], context) -> list[float]:
        """The state after the update at this sample, from `state`, the one before it."""
        if state[_SEEN] < 0.5:  # t_0: the controller has taken no sample yet; K(0) = initial
            return [*state[:_SEEN], 1.0]
        return self._step(state, self._inputs.Eval(context).tolist())

    def _step(self, state: list[float], inputs: list[float]) -> list[float]:
        """The state after the update at this sample k, from the state before it and the
        controller's sample k − 1 on the inputs (the layouts above)."""
        p = self._params
        seen = state[_SEEN]
        U_PID_V, U_PID_F, e_V, e_F, e_s = inputs
        gamma_1, gamma_2, k_V, k_F, U_V_prev, U_F_prev = state[:_SEEN]
        if seen < 1.5:  # the inputs are sample 0: Γ(0) = 0
            gamma_1 = gamma_2 = 0.0
        else:  # eq. 4.1: Γ1 from U_PID_F, Γ2 from U_PID_V, once a previous sample exists
            gamma_1 = accumulate_chattering(gamma_1, U_F_prev, U_PID_F, self._forgetting)
            gamma_2 = accumulate_chattering(gamma_2, U_V_prev, U_PID_V, self._forgetting)
        e_k_V = e_V if self._velocity_error else e_s
        # eq. 4.2-4.3: ΔK(k−1) from |e(k−1)| and Γ(k−1), both of the controller's sample k−1.
        dK_F = fuzzy_gain_change(
            abs(e_F), gamma_1, p.force_error_corners, p.gamma_corners, p.rules
        )
        dK_V = fuzzy_gain_change(abs(e_k_V), gamma_2, self._k_V_corners, p.gamma_corners, p.rules)
        k_V += p.learning_rate * dK_V * _sgn(e_k_V)
        k_F += p.learning_rate * dK_F * _sgn(e_F)
        return [gamma_1, gamma_2, k_V, k_F, U_PID_V, U_PID_F, 2.0]

    def _update(self, context, discrete_state):
        discrete_state.set_value(self._next_state.Eval(context))
