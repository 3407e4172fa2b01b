"""Coulomb friction of the two joints, smoothed (the F_c term of thesis eq. 3.1.1).

Friction is a property of the arm's joints, like the viscous B1, B2: both plants take it
at construction (`AddScaraArm(..., friction=)`, `AnalyticScaraArm(..., friction=)`).
"""

import math
from dataclasses import dataclass

from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import DoorHinge, DoorHingeConfig

from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
)


@dataclass
class CoulombFrictionParameters(Checked):
    """The thesis names F_c1, F_c2 but gives no values. The defaults are the calibration
    study's choice against the chapter 3 numbers (docs/calibration.md)."""

    Fc1: float = 2.0  # N·m, base joint
    Fc2: float = 0.2  # N·m, elbow joint
    velocity_scale: float = 1e-3  # rad/s; tanh(q̇/scale) reaches 0.76 at q̇ = scale

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *non_negative(f"{path}.Fc1", self.Fc1, "N·m"),
            *non_negative(f"{path}.Fc2", self.Fc2, "N·m"),
            *positive(f"{path}.velocity_scale", self.velocity_scale, "rad/s"),
        ]


def coulomb_friction_torque(Fc: float, velocity: float, velocity_scale: float) -> float:
    """Friction torque [N·m] opposing the joint velocity: −F_c·tanh(q̇ / scale).

    tanh replaces sgn so the integrator sees a smooth right-hand side.
    """
    return -Fc * math.tanh(velocity / velocity_scale)


def AddCoulombFriction(
    plant: MultibodyPlant, params: CoulombFrictionParameters, joints=("shoulder", "elbow")
) -> None:
    """Adds −F_c·tanh(q̇/scale) on each of `joints` of an unfinalized plant (F_c1, F_c2).

    Drake's DoorHinge force element applies −(k_df·tanh(ω/ω_s) + k_sf·d(ω) + k_v·ω) −
    k_ts·(θ − θ₀) plus a catch torque; with k_sf = k_v = k_ts = 0 and no catch it is
    exactly coulomb_friction_torque (tests/test_joint_friction.py checks this), computed
    in C++ inside the plant's dynamics. Measured on thesis_ch4 (benchmarks/bench.py):
    0.75 s → 0.62 s for 10 s, against a Python LeafSystem evaluated at each of the
    ~22 000 derivative evaluations.
    """
    params.validate()
    for name, Fc in zip(joints, (params.Fc1, params.Fc2), strict=True):
        config = DoorHingeConfig(
            spring_zero_angle_rad=0.0,
            spring_constant=0.0,
            dynamic_friction_torque=Fc,
            static_friction_torque=0.0,
            viscous_friction=0.0,
            catch_width=0.0,
            catch_torque=0.0,
            motion_threshold=params.velocity_scale,
        )
        plant.AddForceElement(DoorHinge(plant.GetJointByName(name), config))
