"""Smooth Coulomb friction (the F_c term of thesis eq. 3.1.1), in both plants."""

import math

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder

from contour_tracking.systems.analytic_arm import AnalyticScaraArm
from contour_tracking.systems.joint_friction import (
    CoulombFrictionParameters,
    coulomb_friction_torque,
)
from contour_tracking.systems.scara_arm import AddScaraArm, ArmParameters

RNG = np.random.default_rng(7)
PARAMS = CoulombFrictionParameters(Fc1=2.0, Fc2=0.5, velocity_scale=1e-3)


def test_opposes_motion_with_full_magnitude_away_from_zero():
    # At 0.1 rad/s = 100 scales, tanh is 1 to machine precision.
    assert coulomb_friction_torque(2.0, 0.1, 1e-3) == pytest.approx(-2.0, rel=1e-12)
    assert coulomb_friction_torque(0.5, -0.1, 1e-3) == pytest.approx(0.5, rel=1e-12)


def test_smooth_and_odd_near_zero_velocity():
    assert coulomb_friction_torque(2.0, 0.0, 1e-3) == 0.0
    # At one velocity scale: −F_c·tanh(1) = −0.7616·F_c.
    assert coulomb_friction_torque(2.0, 1e-3, 1e-3) == pytest.approx(-2 * math.tanh(1.0))
    # Slope at zero is −F_c/scale: finite (no jump), so the integrator sees a smooth force.
    tiny = 1e-9
    slope = coulomb_friction_torque(2.0, tiny, 1e-3) - coulomb_friction_torque(2.0, -tiny, 1e-3)
    assert slope / (2 * tiny) == pytest.approx(-2.0 / 1e-3, rel=1e-6)


def _urdf_plant(friction):
    plant = AddScaraArm(DiagramBuilder(), friction=friction)
    return plant, plant.CreateDefaultContext()


def _friction_torque_in_urdf_plant(q, v):
    """τ_f the plant applies: M·(q̈ with friction − q̈ without), motors off."""
    accelerations = []
    for friction in (PARAMS, None):
        plant, context = _urdf_plant(friction)
        plant.get_actuation_input_port().FixValue(context, [0.0, 0.0])
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        accelerations.append(plant.EvalTimeDerivatives(context).CopyToVector()[2:])
        M = plant.CalcMassMatrix(context)
    return M @ (accelerations[0] - accelerations[1])


def _friction_torque_in_analytic_plant(q, v):
    accelerations = []
    for friction in (PARAMS, None):
        arm = AnalyticScaraArm(params=ArmParameters(), friction=friction)
        context = arm.CreateDefaultContext()
        arm.GetInputPort("actuation").FixValue(context, [0.0, 0.0])
        arm.GetInputPort("applied_generalized_force").FixValue(context, [0.0, 0.0])
        context.SetContinuousState([*q, *v])
        accelerations.append(arm.EvalTimeDerivatives(context).CopyToVector()[2:])
    plant, context = _urdf_plant(None)
    plant.SetPositions(context, q)
    return plant.CalcMassMatrix(context) @ (accelerations[0] - accelerations[1])


@pytest.mark.parametrize(
    "plant_friction", [_friction_torque_in_urdf_plant, _friction_torque_in_analytic_plant]
)
def test_both_plants_apply_minus_fc_tanh_of_joint_velocity(plant_friction):
    for _ in range(10):
        q = RNG.uniform(-math.pi, math.pi, 2)
        # Velocities from deep in the tanh's linear part to far in its saturation.
        v = RNG.choice([-1.0, 1.0], 2) * 10.0 ** RNG.uniform(-5, 0, 2)
        expected = [
            coulomb_friction_torque(PARAMS.Fc1, v[0], PARAMS.velocity_scale),
            coulomb_friction_torque(PARAMS.Fc2, v[1], PARAMS.velocity_scale),
        ]
        np.testing.assert_allclose(plant_friction(q, v), expected, rtol=1e-9, atol=1e-10)


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (CoulombFrictionParameters(Fc1=-1.0), r"\.Fc1 = -1\.0: must be >= 0 N·m$"),
        (CoulombFrictionParameters(velocity_scale=0.0), r"\.velocity_scale = 0\.0: must be > 0"),
    ],
)
def test_bad_friction_is_refused_with_the_field_named(params, message):
    with pytest.raises(ValueError, match=message):
        AddScaraArm(DiagramBuilder(), friction=params)
    with pytest.raises(ValueError, match=message):
        AnalyticScaraArm(params=ArmParameters(), friction=params)
