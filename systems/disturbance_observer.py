"""The generalized-momentum observer of the SCARA arm, and the disturbance observer and
the adaptive friction compensation built on it (docs/model.md §16.3–16.4).

With p = M(q)·q̇ the joint momentum, eq. 3.1.1 gives ṗ = τ − B·q̇ + β(q, q̇) + τ_d,
β = Ṁ·q̇ − C(q, q̇)·q̇ (M depends on q2 only: Ṁ = ∂M/∂q2·q̇2), and τ_d every joint
torque the model leaves out: the wall's J_Mᵀ·F, the Coulomb friction, model error. The
observer's residual (De Luca & Mattone 2003), sampled at T,

    r(k) = K_O·(p(k) − p(0) − S(k)),   S(k) = S(k−1) + T·(τ(k−1) − B·q̇(k−1) + β(k−1) + r(k−1)),

follows τ_d through a first-order low-pass, ṙ = K_O·(τ_d − r) (discretely, a pole at
1 − K_O·T), from p and the applied torque alone: no acceleration is differenced. τ is
what the motors applied over the last sample: the controller's command plus the
feedforward torque, clamped at the motors' capacities as the plant clamps it.
"""

import copy
import math
from dataclasses import dataclass, field

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.analytic_arm import coriolis_times_velocity, mass_matrix
from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    pair,
    positive,
    raise_first,
)


def momentum(arm, q2: float, v1: float, v2: float) -> tuple[float, float]:
    """p = M(q)·q̇ [N·m·s] (eq. 3.1.2)."""
    (m11, m12), (_, m22) = mass_matrix(arm, q2)
    return (m11 * v1 + m12 * v2, m12 * v1 + m22 * v2)


def momentum_drift(arm, q2: float, v1: float, v2: float) -> tuple[float, float]:
    """β = Ṁ·q̇ − C·q̇ − B·q̇ [N·m]: ṗ − τ − τ_d by the model (module docstring)."""
    a1 = arm.m2 * arm.l1 * arm.lc2  # ∂M/∂q2 = −a1·sin q2·[[2, 1], [1, 0]]
    dm = -a1 * math.sin(q2) * v2
    c1, c2 = coriolis_times_velocity(arm, q2, v1, v2)
    return (dm * (2.0 * v1 + v2) - c1 - arm.B1 * v1, dm * v1 - c2 - arm.B2 * v2)


@dataclass
class DisturbanceObserverParameters(Checked):
    """The task-space disturbance observer's feedforward (systems/disturbance_observer.py):
    the lumped disturbance τ_d − J_Mᵀ·F_s (F_s the sensor's reading) estimated through a
    first-order low-pass of bandwidth `bandwidth`, cancelled by −(r − J_Mᵀ·F_s); the
    hybrid controller's K_R stays `gains`."""

    bandwidth: float = 10.0  # Hz, K_O = 2π·bandwidth
    # [N·s/m, N/N] (k_V, k_F), as K(0)
    gains: list[float] = field(default_factory=lambda: [1.0, 1.0])

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *positive(f"{path}.bandwidth", self.bandwidth, "Hz"),
            *pair(f"{path}.gains", self.gains, "(k_V, k_F)"),
        ]


class MomentumObserverFeedforward(LeafSystem):
    """A feedforward (systems/choices.py) that runs the momentum observer each sample and
    adds a joint torque: inputs arm_state, force_measured and the controller's
    joint_torque_command; outputs feedforward_gains (constant) and feedforward_torque
    (held between samples). A subclass gives _compensation(r, τ_wall, q̇) → τ_ff, and may
    keep estimates of its own after the observer's state."""

    def __init__(self, *, arm, bandwidth: float, gains, period: float, extra_state=()):
        super().__init__()
        raise_first(positive("period", period, "s"))
        self._arm, self._T = copy.deepcopy(arm), period
        self._K = 2.0 * math.pi * bandwidth
        self._state_in = self.DeclareVectorInputPort("arm_state", 4)
        self._force_in = self.DeclareVectorInputPort("force_measured", 2)
        self._command_in = self.DeclareVectorInputPort("joint_torque_command", 2)
        self.DeclareVectorOutputPort(
            "feedforward_gains", 2, lambda context, out: out.SetFromVector(list(gains))
        )
        # State: τ_ff (2), r (2), S (2), p(0) (2), β (2), started, then the subclass's.
        self._state = self.DeclareDiscreteState([0.0] * 11 + list(extra_state))
        self.DeclareVectorOutputPort(
            "feedforward_torque",
            2,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._state).get_value()[:2]
            ),
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        arm, T, K = self._arm, self._T, self._K
        q1, q2, v1, v2 = self._state_in.Eval(context).tolist()
        Fx, Fy = self._force_in.Eval(context).tolist()
        c1, c2 = self._command_in.Eval(context).tolist()
        state = discrete_state.get_mutable_value()
        f1, f2, r1, r2, S1, S2, p01, p02, b1, b2, started, *extra = state.tolist()
        p1, p2 = momentum(arm, q2, v1, v2)
        if started < 0.5:  # the first sample: the momentum's reference, r = 0
            p01, p02 = p1, p2
        else:
            # τ over the last sample: the command held since k − 1 plus τ_ff(k − 1),
            # clamped as the plant clamps it; β(k − 1) and r(k − 1) from the state.
            t1 = min(max(c1 + f1, -arm.tau1_max), arm.tau1_max)
            t2 = min(max(c2 + f2, -arm.tau2_max), arm.tau2_max)
            S1 += T * (t1 + b1 + r1)
            S2 += T * (t2 + b2 + r2)
            r1, r2 = K * (p1 - p01 - S1), K * (p2 - p02 - S2)
        b1, b2 = momentum_drift(arm, q2, v1, v2)
        _, J = tool_tip_position_and_jacobian(q1, q2, arm.l1, arm.l2)
        wall = jacobian_transpose_times(J, Fx, Fy)  # J_Mᵀ·F_s: the measured contact torque
        (f1, f2), extra = self._compensation((r1, r2), wall, (v1, v2), extra)
        state[:] = (f1, f2, r1, r2, S1, S2, p01, p02, b1, b2, 1.0, *extra)

    def _compensation(self, r, wall, velocity, extra):
        raise NotImplementedError


class DisturbanceObserver(MomentumObserverFeedforward):
    """The task-space disturbance observer: the lumped disturbance d = r − J_Mᵀ·F_s (the
    observer's estimate of τ_d less the measured contact), as a task-space force
    J_M⁻ᵀ·d along the tool's normal and tangent, fed forward as −d (the same force, in
    joint space)."""

    def __init__(self, *, arm, params: DisturbanceObserverParameters, period: float):
        params = copy.deepcopy(params)
        params.validate()
        super().__init__(arm=arm, bandwidth=params.bandwidth, gains=params.gains, period=period)

    def _compensation(self, r, wall, velocity, extra):
        return (wall[0] - r[0], wall[1] - r[1]), extra
