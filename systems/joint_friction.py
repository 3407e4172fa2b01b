"""Coulomb friction of the two joints, smoothed (the F_c term of thesis eq. 3.1.1)."""

import math
from dataclasses import dataclass

from pydrake.systems.framework import BasicVector, LeafSystem


@dataclass
class CoulombFrictionParameters:
    """The thesis names F_c1, F_c2 but gives no values. The defaults are the calibration
    study's choice against the chapter 3 numbers (docs/calibration.md)."""

    Fc1: float = 2.0  # N·m, base joint
    Fc2: float = 0.2  # N·m, elbow joint
    velocity_scale: float = 1e-3  # rad/s; tanh(q̇/scale) reaches 0.76 at q̇ = scale


def coulomb_friction_torque(Fc: float, velocity: float, velocity_scale: float) -> float:
    """Friction torque [N·m] opposing the joint velocity: −F_c·tanh(q̇ / scale).

    tanh replaces sgn so the integrator sees a smooth right-hand side.
    """
    return -Fc * math.tanh(velocity / velocity_scale)


class CoulombJointFriction(LeafSystem):
    """Smooth Coulomb friction torques on the two joints.

    .. pydrake_system::
        name: CoulombJointFriction
        input_ports:
        - arm_state
        output_ports:
        - friction_torque

    friction_torque [N·m] goes to the plant's applied_generalized_force input: it is the
    −F_c(q̇) term of eq. 3.1.1 moved to the right-hand side.
    """

    def __init__(self, *, params: CoulombFrictionParameters | None = None):
        super().__init__()
        params = params or CoulombFrictionParameters()
        if params.Fc1 < 0 or params.Fc2 < 0:
            raise ValueError(f"friction Fc1, Fc2 must be >= 0 N·m, got {params.Fc1}, {params.Fc2}")
        if not params.velocity_scale > 0:
            raise ValueError(
                f"friction velocity_scale must be > 0 rad/s, got {params.velocity_scale}"
            )
        self._Fc = (params.Fc1, params.Fc2)
        self._velocity_scale = params.velocity_scale
        self._arm_state = self.DeclareVectorInputPort("arm_state", 4)
        self.DeclareVectorOutputPort("friction_torque", 2, self._calc_friction_torque)

    def _calc_friction_torque(self, context, output: BasicVector):
        _, _, v1, v2 = self._arm_state.Eval(context)
        (Fc1, Fc2), scale = self._Fc, self._velocity_scale
        output.SetFromVector(
            (coulomb_friction_torque(Fc1, v1, scale), coulomb_friction_torque(Fc2, v2, scale))
        )
