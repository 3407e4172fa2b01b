"""Smooth Coulomb friction (the F_c term of thesis eq. 3.1.1)."""

import math

import numpy as np
import pytest

from systems.joint_friction import CoulombFrictionParameters, CoulombJointFriction


def friction_out(params, v1, v2):
    system = CoulombJointFriction(params=params)
    context = system.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(context, [0.3, -0.2, v1, v2])
    return system.GetOutputPort("friction_torque").Eval(context)


def test_zero_friction_gives_zero_torque():
    no_friction = CoulombFrictionParameters(Fc1=0.0, Fc2=0.0)
    np.testing.assert_array_equal(friction_out(no_friction, 0.5, -0.5), [0, 0])


def test_opposes_motion_with_full_magnitude_away_from_zero():
    p = CoulombFrictionParameters(Fc1=2.0, Fc2=0.5, velocity_scale=1e-3)
    # At 0.1 rad/s = 100 scales, tanh is 1 to machine precision.
    np.testing.assert_allclose(friction_out(p, 0.1, -0.1), [-2.0, 0.5], rtol=1e-12)
    np.testing.assert_allclose(friction_out(p, -0.1, 0.1), [2.0, -0.5], rtol=1e-12)


def test_smooth_and_odd_near_zero_velocity():
    p = CoulombFrictionParameters(Fc1=2.0, Fc2=0.5, velocity_scale=1e-3)
    np.testing.assert_array_equal(friction_out(p, 0.0, 0.0), [0.0, 0.0])
    # At one velocity scale: −F_c·tanh(1) = −0.7616·F_c.
    np.testing.assert_allclose(
        friction_out(p, 1e-3, 1e-3), [-2 * math.tanh(1), -0.5 * math.tanh(1)]
    )
    # Slope at zero is −F_c/scale: finite (no jump), so the integrator sees a smooth force.
    tiny = 1e-9
    slope = (friction_out(p, tiny, 0)[0] - friction_out(p, -tiny, 0)[0]) / (2 * tiny)
    assert slope == pytest.approx(-2.0 / 1e-3, rel=1e-6)


def test_negative_friction_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match="Fc1, Fc2 must be >= 0"):
        CoulombJointFriction(params=CoulombFrictionParameters(Fc1=-1.0))
    with pytest.raises(ValueError, match="velocity_scale must be > 0"):
        CoulombJointFriction(params=CoulombFrictionParameters(velocity_scale=0.0))


def test_output_depends_on_the_arm_state_input():
    system = CoulombJointFriction()
    assert system.HasDirectFeedthrough(0, 0)
