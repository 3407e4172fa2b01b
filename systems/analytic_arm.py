"""The SCARA arm as thesis eq. 3.1.1-3.1.3 integrated directly, without a MultibodyPlant.

A drop-in alternative to `systems.scara_arm.AddScaraArm` for a continuous-time arm: the
same input and output ports (names, sizes, meaning, effort-limit clamping, no direct
feedthrough to the state output), but the right-hand side is the 2×2 closed form of the
thesis, evaluated with scalar `math`.
"""

import math

from pydrake.systems.framework import ContinuousStateIndex, LeafSystem

from contour_tracking.systems.joint_friction import (
    CoulombFrictionParameters,
    coulomb_friction_torque,
)
from contour_tracking.systems.scara_arm import ArmParameters


def _inertia_coefficients(p: ArmParameters) -> tuple[float, float, float, float]:
    """(a0, a1, b0, d) [kg·m²] of Table 3.1.1 such that, by eq. 3.1.2,

        diag(J1, J2) + D(q) = [[a0 + 2·a1·cos q2, b0 + a1·cos q2], [b0 + a1·cos q2, d]],

    and a1 = m2·l1·lc2 is also the factor of C in eq. 3.1.3.
    """
    a0 = p.m1 * p.lc1**2 + p.m2 * (p.l1**2 + p.lc2**2) + p.I1 + p.I2 + p.J1
    a1 = p.m2 * p.l1 * p.lc2
    b0 = p.m2 * p.lc2**2 + p.I2
    d = b0 + p.J2
    return (float(a0), float(a1), float(b0), float(d))


def mass_matrix(
    params: ArmParameters, q2: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """diag(J1, J2) + D(q) [kg·m²] of eq. 3.1.1-3.1.2; it depends on the elbow angle only."""
    a0, a1, b0, d = _inertia_coefficients(params)
    c2 = math.cos(q2)
    M12 = b0 + a1 * c2
    return ((a0 + 2.0 * a1 * c2, M12), (M12, d))


def coriolis_times_velocity(
    params: ArmParameters, q2: float, v1: float, v2: float
) -> tuple[float, float]:
    """C(q, q̇)·q̇ [N·m] of eq. 3.1.3, C = m2·l1·lc2·sin q2·[[−q̇2, −(q̇1 + q̇2)], [q̇1, 0]]."""
    h = params.m2 * params.l1 * params.lc2 * math.sin(q2)
    return (-h * (2.0 * v1 + v2) * v2, h * v1 * v1)


class AnalyticScaraArm(LeafSystem):
    """The direct-drive SCARA arm of thesis eq. 3.1.1-3.1.3 as a continuous-time system.

    .. pydrake_system::
        name: AnalyticScaraArm
        input_ports:
        - actuation
        - applied_generalized_force
        output_ports:
        - state

    Continuous state x = (q1, q2, q̇1, q̇2) [rad, rad, rad/s, rad/s] (q1 from the world +x
    axis, q2 relative to link 1), integrated from

        (diag(J1, J2) + D(q)) q̈ = τ_clamped + τ_ext − C(q, q̇) q̇ − diag(B1, B2) q̇ + τ_f,

    eq. 3.1.1 with the J_Mᵀ F_e term arriving through τ_ext and the Coulomb friction
    τ_f = −F_c·tanh(q̇/scale) when `friction` is given (None: τ_f = 0); no gravity (the
    arm is horizontal).

    - actuation (2) [N·m]: the joint torque command τ, clamped per joint to
      ±tau1_max, ±tau2_max as the MultibodyPlant's effort limits do.
    - applied_generalized_force (2) [N·m]: τ_ext, added unclamped (the wall's contact
      torque).
    - state (4): x, from the continuous state alone (no direct feedthrough), so it takes
      the place of the MultibodyPlant's state output in a diagram.

    The constructor copies the numbers it needs from `params`, so later changes to that
    (mutable) dataclass do not reach the system.
    """

    def __init__(
        self, *, params: ArmParameters, friction: CoulombFrictionParameters | None = None
    ):
        super().__init__()
        params.validate()
        if friction is not None:
            friction.validate()
        self._inertia = _inertia_coefficients(params)
        self._damping = (float(params.B1), float(params.B2))  # N·m·s/rad
        self._tau_max = (float(params.tau1_max), float(params.tau2_max))  # N·m
        self._coulomb = (
            (0.0, 0.0, 1.0)
            if friction is None
            else (float(friction.Fc1), float(friction.Fc2), float(friction.velocity_scale))
        )  # (F_c1 [N·m], F_c2 [N·m], scale [rad/s])
        self.DeclareContinuousState(2, 2, 0)  # q1, q2 | q̇1, q̇2; q̇ = v by default
        self._actuation = self.DeclareVectorInputPort("actuation", 2)
        self._applied_generalized_force = self.DeclareVectorInputPort(
            "applied_generalized_force", 2
        )
        self._state = self.DeclareStateOutputPort("state", ContinuousStateIndex(0))

    def SetPositions(self, context, q) -> None:
        """Sets the joint angles (q1, q2) [rad] in this system's `context`, velocities kept.

        `context` is this system's own context; inside a diagram pass
        `arm.GetMyMutableContextFromRoot(root_context)`, as with
        `MultibodyPlant.SetPositions`.
        """
        if len(q) != 2:
            raise ValueError(f"SetPositions: expected 2 joint angles, got {len(q)}")
        x = context.get_mutable_continuous_state_vector()
        x.SetAtIndex(0, float(q[0]))
        x.SetAtIndex(1, float(q[1]))

    def SetVelocities(self, context, v) -> None:
        """Sets the joint velocities (q̇1, q̇2) [rad/s] in this system's `context`, as
        `MultibodyPlant.SetVelocities` (angles kept)."""
        if len(v) != 2:
            raise ValueError(f"SetVelocities: expected 2 joint velocities, got {len(v)}")
        x = context.get_mutable_continuous_state_vector()
        x.SetAtIndex(2, float(v[0]))
        x.SetAtIndex(3, float(v[1]))

    def DoCalcTimeDerivatives(self, context, derivatives):
        # Runs at every integrator stage: scalars and `math` only; tolist() hands over
        # Python floats, on which arithmetic is faster than on numpy scalars.
        _, q2, v1, v2 = context.get_continuous_state_vector().CopyToVector().tolist()
        tau1, tau2 = self._actuation.Eval(context).tolist()
        ext1, ext2 = self._applied_generalized_force.Eval(context).tolist()
        tau1_max, tau2_max = self._tau_max
        B1, B2 = self._damping
        a0, a1, b0, M22 = self._inertia
        Fc1, Fc2, scale = self._coulomb
        c2, s2 = math.cos(q2), math.sin(q2)
        # Effort limits, as MultibodyPlant applies them to its actuation input.
        tau1 = min(max(tau1, -tau1_max), tau1_max)
        tau2 = min(max(tau2, -tau2_max), tau2_max)
        # C(q, q̇)·q̇ of eq. 3.1.3: h·(−2·q̇1·q̇2 − q̇2², q̇1²), h = m2·l1·lc2·sin q2.
        h = a1 * s2
        r1 = tau1 + ext1 + h * (2.0 * v1 + v2) * v2 - B1 * v1
        r2 = tau2 + ext2 - h * v1 * v1 - B2 * v2
        r1 += coulomb_friction_torque(Fc1, v1, scale)
        r2 += coulomb_friction_torque(Fc2, v2, scale)
        # diag(J) + D(q) of eq. 3.1.2 (symmetric, positive definite), inverted in closed
        # form: [[M11, M12], [M12, M22]]⁻¹ = [[M22, −M12], [−M12, M11]] / det.
        M11 = a0 + 2.0 * a1 * c2
        M12 = b0 + a1 * c2
        inv_det = 1.0 / (M11 * M22 - M12 * M12)
        derivatives.get_mutable_vector().SetFromVector(
            (v1, v2, (M22 * r1 - M12 * r2) * inv_det, (M11 * r2 - M12 * r1) * inv_det)
        )
