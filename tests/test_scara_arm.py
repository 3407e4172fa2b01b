"""The URDF arm against the closed forms of thesis eq. 3.1.1-3.1.3 and 3.2.18-3.2.19."""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from contour_tracking import urdf
from contour_tracking.systems.kinematics import (
    inverse_kinematics,
    tool_tip_jacobian,
    tool_tip_position,
)
from contour_tracking.systems.scara_arm import AddScaraArm, ArmParameters, arm_urdf

P = ArmParameters()
RNG = np.random.default_rng(20131)
STATES = [
    (RNG.uniform(-np.pi, np.pi, 2), RNG.uniform(-3.0, 3.0, 2)) for _ in range(120)
]  # (q [rad], q̇ [rad/s])


def mass_matrix_closed_form(q2):
    """diag(J1, J2) + D(q) of eq. 3.1.1-3.1.2, straight from Table 3.1.1."""
    m1, m2, l1, lc1, lc2, I1, I2 = P.m1, P.m2, P.l1, P.lc1, P.lc2, P.I1, P.I2
    c2 = math.cos(q2)
    D11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    D12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    D22 = m2 * lc2**2 + I2
    return np.array([[D11 + P.J1, D12], [D12, D22 + P.J2]])


def coriolis_closed_form(q2, v):
    """C(q, q̇)·q̇ of eq. 3.1.3."""
    h = P.m2 * P.l1 * P.lc2 * math.sin(q2)
    C = h * np.array([[-v[1], -(v[0] + v[1])], [v[0], 0.0]])
    return C @ v


@pytest.fixture(scope="module")
def arm():
    builder = DiagramBuilder()
    plant = AddScaraArm(builder)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    return diagram, plant, plant.GetMyMutableContextFromRoot(context), context


def test_shipped_urdf_is_the_generated_default_model():
    # The installed file and the generator never drift apart.
    assert urdf.SCARA_ARM_URDF.read_text() == arm_urdf(ArmParameters())


def test_mass_matrix_and_bias_match_closed_form(arm):
    _, plant, context, _ = arm
    for q, v in STATES:
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        np.testing.assert_allclose(
            plant.CalcMassMatrix(context), mass_matrix_closed_form(q[1]), rtol=1e-13, atol=1e-14
        )
        np.testing.assert_allclose(
            plant.CalcBiasTerm(context), coriolis_closed_form(q[1], v), rtol=1e-12, atol=1e-12
        )


def test_tool_tip_position_and_jacobian_match_closed_form(arm):
    _, plant, context, _ = arm
    tip = plant.GetFrameByName("tool_tip")
    world = plant.world_frame()
    for q, _ in STATES[:30]:
        plant.SetPositions(context, q)
        q1, q2 = q
        expected_xy = [
            P.l1 * math.cos(q1) + P.l2 * math.cos(q1 + q2),
            P.l1 * math.sin(q1) + P.l2 * math.sin(q1 + q2),
        ]
        drake_xyz = tip.CalcPoseInWorld(context).translation()
        np.testing.assert_allclose(drake_xyz, [*expected_xy, 0.0], atol=1e-14)
        np.testing.assert_allclose(tool_tip_position(q1, q2, P.l1, P.l2), expected_xy, atol=1e-15)
        J_drake = plant.CalcJacobianTranslationalVelocity(
            context, JacobianWrtVariable.kV, tip, [0, 0, 0], world, world
        )
        np.testing.assert_allclose(J_drake[2], 0.0, atol=1e-15)  # planar
        np.testing.assert_allclose(tool_tip_jacobian(q1, q2, P.l1, P.l2), J_drake[:2], atol=1e-14)


def test_joint_damping_appears_as_minus_B_qdot(arm):
    diagram, plant, context, root = arm
    plant.get_actuation_input_port().FixValue(context, [0.0, 0.0])
    for q, v in STATES[:20]:
        plant.SetPositions(context, q)
        plant.SetVelocities(context, v)
        vdot = plant.EvalTimeDerivatives(context).CopyToVector()[2:]
        # M v̇ + C q̇ + B q̇ = 0 with no torque applied (eq. 3.1.1).
        residual = mass_matrix_closed_form(q[1]) @ vdot + coriolis_closed_form(q[1], v)
        np.testing.assert_allclose(residual, -np.array([P.B1, P.B2]) * v, atol=1e-10)


def test_effort_limits_are_the_motor_capacities(arm):
    _, plant, _, _ = arm
    limits = [plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()]
    assert limits == [200.0, 40.0]


def test_changed_parameters_reach_the_plant():
    builder = DiagramBuilder()
    heavier = ArmParameters(m2=5.0, J2=0.05)
    plant = AddScaraArm(builder, params=heavier)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, [0.0, 0.0])
    # D22 + J2 = m2·lc2² + I2 + J2 at the new values.
    assert plant.CalcMassMatrix(context)[1, 1] == pytest.approx(5.0 * 0.09**2 + 0.04 + 0.05)


def test_time_step_chooses_continuous_or_discrete_plant():
    continuous = AddScaraArm(DiagramBuilder())
    discrete = AddScaraArm(DiagramBuilder(), time_step=1e-3)
    assert continuous.num_continuous_states() == 4 and continuous.time_step() == 0.0
    assert discrete.num_continuous_states() == 0 and discrete.time_step() == 1e-3


@pytest.mark.parametrize("elbow_sign", [1, -1])
def test_inverse_kinematics_round_trip(elbow_sign):
    q1, q2 = inverse_kinematics(0.47, 0.2, P.l1, P.l2, elbow_sign)
    assert math.copysign(1, q2) == elbow_sign
    np.testing.assert_allclose(tool_tip_position(q1, q2, P.l1, P.l2), [0.47, 0.2], atol=1e-14)


def test_inverse_kinematics_out_of_reach_names_the_reach():
    with pytest.raises(ValueError, match="reaches only 0.1200 m to 0.6800 m"):
        inverse_kinematics(0.7, 0.2, P.l1, P.l2)


@pytest.mark.parametrize("scene_graph", [False, True])
def test_scene_graph_is_added_only_on_request_with_the_link_visuals(scene_graph):
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, scene_graph=scene_graph)
    assert plant.geometry_source_is_registered() == scene_graph
    visuals = [
        len(plant.GetVisualGeometriesForBody(plant.GetBodyByName(body)))
        for body in ("link1", "link2")
    ]
    assert visuals == ([1, 1] if scene_graph else [0, 0])
