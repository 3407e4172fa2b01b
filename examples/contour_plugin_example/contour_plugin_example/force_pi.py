"""A force-PI controller along the contour's normal with a tangential PD on the arc
length, sampled every controller.period: the kind of law a user brings.

At each sample k, with the tip p, ṗ from the arm state, the contour's frame (n, t, s)
at p and the sensor's normal reading F_s·n (the contract's normal_force_measured):

    e_F = ref_n − F_s·n,   I += T·e_F,
    F_cmd = −(ref_n + k_P·e_F + k_I·I + b_n·(n·ṗ))·n + (k_s·(s_ref − s) + b_t·(ref_t − t·ṗ))·t,
    τ = J_Mᵀ F_cmd (held until the next sample).
"""

import copy
from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from contour_tracking.systems.parameter_checks import Checked, non_negative, positive
from contour_tracking.systems.registry import Choice, around_defaults


@dataclass
class ForcePITangentPDParameters(Checked):
    k_P: float = 1.0  # N/N, force proportional gain
    k_I: float = 10.0  # 1/s, force integral gain
    b_n: float = 200.0  # N·s/m, damping along the normal
    k_s: float = 2000.0  # N/m, arc-length stiffness
    b_t: float = 300.0  # N·s/m, tangential velocity gain
    period: float = 0.002  # s, the loop's sample period

    def errors(self, path: str):
        gains = ("k_P", "k_I", "b_n", "k_s", "b_t")
        return [
            *(e for g in gains for e in non_negative(f"{path}.{g}", getattr(self, g))),
            *positive(f"{path}.period", self.period, "s"),
        ]


class ForcePITangentPD(LeafSystem):
    def __init__(self, scenario):
        super().__init__()
        self.params = copy.deepcopy(scenario.controller)
        self.params.validate()
        self.arm, self.surface = scenario.arm, scenario.wall.geometry()
        self.state_in = self.DeclareVectorInputPort("arm_state", 4)
        self.force_in = self.DeclareVectorInputPort("normal_force_measured", 1)
        self.references_in = self.DeclareVectorInputPort("references", 3)
        self.tau = self.DeclareDiscreteState(2)
        self.integral = self.DeclareDiscreteState(1)
        self.DeclareStateOutputPort("joint_torque_command", self.tau)
        self.DeclarePeriodicDiscreteUpdateEvent(self.params.period, 0.0, self.update)

    def update(self, context, state):
        p = self.params
        q1, q2, v1, v2 = self.state_in.Eval(context)
        ref_n, ref_t, s_ref = self.references_in.Eval(context)
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, self.arm.l1, self.arm.l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        frame = self.surface.frame(float(x), float(y))
        (nx, ny), (tx, ty) = frame.normal, frame.tangent
        e_F = ref_n - self.force_in.Eval(context)[0]
        integral = context.get_discrete_state(self.integral).GetAtIndex(0) + p.period * e_F
        push = ref_n + p.k_P * e_F + p.k_I * integral + p.b_n * (nx * vx + ny * vy)
        slide = p.k_s * (s_ref - frame.s) + p.b_t * (ref_t - (tx * vx + ty * vy))
        F = (-push * nx + slide * tx, -push * ny + slide * ty)
        state.set_value(self.tau, jacobian_transpose_times(J, *F))
        state.set_value(self.integral, [integral])


CONTROLLERS.register(
    Choice(
        "force_pi_tangent_pd",
        ForcePITangentPDParameters,
        ForcePITangentPD,
        around_defaults(ForcePITangentPDParameters, ("k_P", "k_I", "b_n", "k_s", "b_t")),
        description="force PI along the normal, PD on the arc length",
    )
)
