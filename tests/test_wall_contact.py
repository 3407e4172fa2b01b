"""The spring-damper wall of thesis eq. 3.2.14-3.2.17 on hand-computed cases."""

import math

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.symbolic import Expression, Variable
from pydrake.systems.framework import DiagramBuilder, LeafSystem
from pydrake.systems.primitives import SymbolicVectorSystem

from contour_tracking.systems.contour import (
    Circle,
    FilletedPolyline,
    LineGeometry,
    PolynomialWall,
    SineWall,
)
from contour_tracking.systems.kinematics import inverse_kinematics
from contour_tracking.systems.scara_arm import AddScaraArm
from contour_tracking.systems.wall_contact import (
    HuntCrossley,
    WallContact,
    WallParameters,
    wall_normal_force,
)
from contour_tracking.systems.wall_line import PointNormalLine, WallLine

L1, L2 = 0.4, 0.28  # m, Table 3.1.1
THESIS_WALL = WallLine.from_thesis(0.0, -2.0, 0.5, 0.5)  # Table 3.2.3: x = 0.5 m
K, KB = 1e5, 200.0  # N/m, N·s/m


def test_thesis_line_is_x_half_with_solid_beyond():
    assert THESIS_WALL.point == (0.5, 0.5)
    assert THESIS_WALL.outward_normal == pytest.approx((-1.0, 0.0))
    assert THESIS_WALL.tangent == pytest.approx((0.0, 1.0))
    assert THESIS_WALL.penetration(0.51, 3.0) == pytest.approx(0.01)
    assert THESIS_WALL.penetration(0.47, -1.0) == pytest.approx(-0.03)
    # The defaults are the same line.
    assert WallLine() == THESIS_WALL
    assert WallParameters().line.geometry() == THESIS_WALL
    assert PointNormalLine().geometry() == THESIS_WALL


def test_opposite_solid_side_flips_the_normal():
    flipped = WallLine.from_thesis(0.0, -2.0, 0.5, 0.5, solid_side=-1)
    assert flipped.outward_normal == pytest.approx((1.0, 0.0))
    assert flipped.penetration(0.49, 0.0) == pytest.approx(0.01)


@pytest.mark.parametrize(
    ("x", "vx", "expected"),
    [
        (0.47, 0.5, 0.0),  # 3 cm off the wall, moving in: no force
        (0.50, 0.1, 0.0),  # exactly on the surface: no penetration, no force
        (0.501, 0.0, 100.0),  # 1 mm in at rest: k·δ = 1e5·1e-3
        (0.501, 0.02, 104.0),  # moving in at 2 cm/s: + k_b·δ̇ = 200·0.02
        (0.501, -0.02, 100.0),  # moving out: the damper is off, the wall never pulls
        (0.5002, -5.0, 20.0),  # fast outward: still only the spring 1e5·2e-4
    ],
)
def test_normal_force_on_the_thesis_wall(x, vx, expected):
    F_N = wall_normal_force(LineGeometry(THESIS_WALL), K, KB, x, 0.2, vx, 0.3).Evaluate()
    assert F_N == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_tangential_velocity_adds_no_damping():
    wall = LineGeometry(THESIS_WALL)
    assert wall_normal_force(wall, K, KB, 0.501, 0.0, 0.0, 5.0).Evaluate() == pytest.approx(100.0)


def test_inclined_wall():
    # Line through (0.5, 0) at 30° from the y axis; outward normal n = (−cos30°, sin30°).
    n = (-math.cos(math.radians(30)), math.sin(math.radians(30)))
    line = WallLine.from_point_normal((0.5, 0.0), (2 * n[0], 2 * n[1]))  # any length
    assert line.outward_normal == pytest.approx(n)
    depth = 0.002  # m
    x, y = 0.5 - depth * n[0], 0.0 - depth * n[1]
    v_in = 0.01  # m/s along −n
    F_N = wall_normal_force(LineGeometry(line), K, KB, x, y, -v_in * n[0], -v_in * n[1]).Evaluate()
    assert F_N == pytest.approx(K * depth + KB * v_in)
    # The thesis (a, b, c, d) form of the same line: as for Table 3.2.3, whose direction
    # (a, b) = (0, −2) is against the tangent (0, 1), direction (a, b) = −t and side +1.
    t = line.tangent
    same = WallLine.from_thesis(-t[0], -t[1], 0.5, 0.0, solid_side=1)
    assert same.outward_normal == pytest.approx(n)


def test_degenerate_lines_are_refused():
    with pytest.raises(ValueError, match=r"^ThesisLine\.b = 0\.0: must be non-zero when"):
        WallLine.from_thesis(0.0, 0.0, 0.5, 0.5)
    with pytest.raises(ValueError, match=r"^PointNormalLine\.normal = \[0\.0, 0\.0\]: must be"):
        WallLine.from_point_normal((0.5, 0.5), (0.0, 0.0))
    with pytest.raises(ValueError, match=r"^ThesisLine\.solid_side = 0: must be one of 1, -1"):
        WallLine.from_thesis(0.0, -2.0, 0.5, 0.5, solid_side=0)


def wall_outputs(q, v):
    wall = WallContact(l1=L1, l2=L2)  # the default WallParameters: Table 3.2.3
    context = wall.CreateDefaultContext()
    wall.GetInputPort("arm_state").FixValue(context, [*q, *v])
    return (
        wall.GetOutputPort("normal_contact_force").Eval(context)[0],
        wall.GetOutputPort("tool_tip_force").Eval(context),
        wall.GetOutputPort("contact_joint_torque").Eval(context),
    )


def test_system_outputs_in_contact():
    q = inverse_kinematics(0.501, 0.2, L1, L2)  # 1 mm into the wall, at rest
    F_N, tip_force, torque = wall_outputs(q, (0.0, 0.0))
    assert F_N == pytest.approx(100.0)
    np.testing.assert_allclose(tip_force, [-100.0, 0.0], atol=1e-9)  # pushes the tool back, −x
    # J_Mᵀ F by hand: τ = (−y·Fx, −(y − l1·sin q1)·Fx) for F = (Fx, 0).
    y_elbow = L1 * math.sin(q[0])
    np.testing.assert_allclose(torque, [0.2 * 100.0, (0.2 - y_elbow) * 100.0], rtol=1e-9)


def test_system_outputs_out_of_contact_are_zero():
    q = inverse_kinematics(0.47, 0.2, L1, L2)
    F_N, tip_force, torque = wall_outputs(q, (1.0, -1.0))
    assert F_N == 0.0
    np.testing.assert_array_equal(tip_force, [0.0, 0.0])
    np.testing.assert_array_equal(torque, [0.0, 0.0])


def test_outputs_depend_on_the_arm_state_input():
    wall = WallContact(l1=L1, l2=L2)
    assert all(wall.HasDirectFeedthrough(0, k) for k in range(wall.num_output_ports()))


def test_negative_stiffness_is_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"^WallParameters\.k_wall = -1\.0: must be >= 0 N/m$"):
        WallContact(l1=L1, l2=L2, params=WallParameters(k_wall=-1.0))
    with pytest.raises(ValueError, match=r"^WallParameters\.k_b_wall = -1\.0: must be >= 0"):
        WallContact(l1=L1, l2=L2, params=WallParameters(k_b_wall=-1.0))


def test_outputs_match_an_independent_multibody_computation_on_an_inclined_wall():
    # Kinematics from the MultibodyPlant instead of the closed forms the law is built from.
    params = WallParameters(line=PointNormalLine(point=[0.5, 0.3], normal=[-1.0, 0.5]))
    line = params.line.geometry()
    wall = WallContact(l1=L1, l2=L2, params=params)
    context = wall.CreateDefaultContext()
    plant = AddScaraArm(DiagramBuilder())
    plant_context = plant.CreateDefaultContext()
    tip, world = plant.GetFrameByName("tool_tip"), plant.world_frame()
    rng = np.random.default_rng(11)
    checked = 0
    while checked < 20:
        q = inverse_kinematics(rng.uniform(0.45, 0.55), rng.uniform(0.2, 0.4), L1, L2)
        v = rng.uniform(-0.5, 0.5, 2)
        plant.SetPositions(plant_context, q)
        p = plant.CalcPointsPositions(plant_context, tip, [0, 0, 0], world)[:2, 0]
        J = plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, tip, [0, 0, 0], world, world
        )[:2]
        n = np.array(line.outward_normal)
        depth = (np.array(line.point) - p) @ n
        depth_rate = -(J @ v) @ n
        F_N = K * depth + KB * max(depth_rate, 0.0) if depth > 0 else 0.0
        wall.GetInputPort("arm_state").FixValue(context, [*q, *v])
        measured = wall.GetOutputPort("normal_contact_force").Eval(context)[0]
        assert measured == pytest.approx(F_N, rel=1e-9, abs=1e-9)
        np.testing.assert_allclose(
            wall.GetOutputPort("tool_tip_force").Eval(context), F_N * n, rtol=1e-9, atol=1e-9
        )
        np.testing.assert_allclose(
            wall.GetOutputPort("contact_joint_torque").Eval(context),
            J.T @ (F_N * n),
            rtol=1e-9,
            atol=1e-9,
        )
        checked += depth > 0  # count the states in contact; the others check F_N = 0


def test_the_law_is_symbolic_leaf_systems_whose_only_state_is_constant():
    wall = WallContact(l1=L1, l2=L2)
    laws = [s for s in wall.GetSystems() if isinstance(s, SymbolicVectorSystem)]
    assert sorted(s.get_name() for s in laws) == ["force_law", "torque_law"]
    assert all(isinstance(s, LeafSystem) for s in laws)
    # One placeholder state per law (Drake needs one in a continuous-time
    # SymbolicVectorSystem); its derivative is 0, so it never changes.
    context = wall.CreateDefaultContext()
    q = inverse_kinematics(0.501, 0.2, L1, L2)  # in contact, moving
    wall.GetInputPort("arm_state").FixValue(context, [*q, 0.3, -0.2])
    assert wall.num_continuous_states() == 2
    np.testing.assert_array_equal(wall.EvalTimeDerivatives(context).CopyToVector(), [0, 0])


def _wall_at(params, q, qdot):
    wall = WallContact(l1=L1, l2=L2, params=params)
    context = wall.CreateDefaultContext()
    wall.GetInputPort("arm_state").FixValue(context, [*q, *qdot])
    return wall, context


def test_contact_friction_opposes_the_sliding_along_the_tangent():
    # The thesis wall, the tip 1 mm in and sliding +y (along t) at 2 cm/s, μ = 0.3.
    q = inverse_kinematics(0.501, 0.3, L1, L2, -1)
    s1, c1 = np.sin(q[0]), np.cos(q[0])
    s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    J = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    qdot = np.linalg.solve(J, [0.0, 0.02])
    mu, v_s = 0.3, 1e-3
    params = WallParameters(friction_coefficient=mu, friction_velocity_scale=v_s)
    wall, context = _wall_at(params, q, qdot)
    F_N = K * 0.001  # no damping: the tip moves along the wall, not into it
    F_t = -mu * F_N * np.tanh(0.02 / v_s)  # against the motion, along t = (0, 1)
    force = wall.GetOutputPort("tool_tip_force").Eval(context)
    np.testing.assert_allclose(force, [-F_N, F_t], rtol=1e-9)
    np.testing.assert_allclose(
        wall.GetOutputPort("contact_joint_torque").Eval(context), J.T @ force, rtol=1e-9
    )
    assert wall.GetOutputPort("normal_contact_force").Eval(context)[0] == pytest.approx(F_N)
    # μ = 0, the default: no tangential force at all.
    frictionless, context = _wall_at(WallParameters(), q, qdot)
    assert frictionless.GetOutputPort("tool_tip_force").Eval(context)[1] == 0.0


CURVED = {  # a contour and the arc-length range [m] sampled on it, inside the arm's reach
    "disc": (Circle(centre=[0.6, 0.3], radius=0.1), (0.0, 0.06)),
    "fillet": (  # the second half of the straight, the arc (s 0.13-0.161), the top face
        FilletedPolyline(points=[[0.5, 0.2], [0.5, 0.35], [0.65, 0.35]], fillet_radius=0.02),
        (0.08, 0.2),
    ),
    "sine": (SineWall(amplitude=0.005, wavelength=0.2, origin=[0.5, 0.2]), (0.0, 0.2)),
}


@pytest.mark.parametrize("name", sorted(CURVED))
def test_a_curved_contours_staged_law_matches_its_frame_in_floats(name):
    # The staged law (kinematics, then the contour's frame, then the force) against the
    # frame computed in floats at the MultibodyPlant's tool tip, with contact friction.
    mu, v_s = 0.3, 1e-3
    contour, (s_low, s_high) = CURVED[name]
    params = WallParameters(contour=contour, friction_coefficient=mu, friction_velocity_scale=v_s)
    surface = params.geometry()
    wall = WallContact(l1=L1, l2=L2, params=params)
    names = {s.get_name() for s in wall.GetSystems()}
    assert {"tip_kinematics", "contour_frame", "torque_law", "force_law"} <= names
    context = wall.CreateDefaultContext()
    plant = AddScaraArm(DiagramBuilder())
    plant_context = plant.CreateDefaultContext()
    tip, world = plant.GetFrameByName("tool_tip"), plant.world_frame()
    rng = np.random.default_rng(5)
    in_contact = 0
    for s in rng.uniform(s_low, s_high, 30):
        on = surface.frame_at(s)
        point = np.array(surface.point_at(s)) - rng.uniform(-0.002, 0.004) * np.array(on.normal)
        q = inverse_kinematics(*point, L1, L2, -1)
        v = rng.uniform(-0.5, 0.5, 2)
        plant.SetPositions(plant_context, q)
        p = plant.CalcPointsPositions(plant_context, tip, [0, 0, 0], world)[:2, 0]
        J = plant.CalcJacobianTranslationalVelocity(
            plant_context, JacobianWrtVariable.kV, tip, [0, 0, 0], world, world
        )[:2]
        frame = surface.frame(float(p[0]), float(p[1]))
        n, t, p_dot = np.array(frame.normal), np.array(frame.tangent), J @ v
        depth = frame.penetration
        F_N = K * depth + KB * max(-(p_dot @ n), 0.0) if depth > 0 else 0.0
        force = F_N * n - mu * F_N * np.tanh((p_dot @ t) / v_s) * t
        wall.GetInputPort("arm_state").FixValue(context, [*q, *v])
        assert wall.GetOutputPort("normal_contact_force").Eval(context)[0] == pytest.approx(
            F_N, rel=1e-9, abs=1e-9
        )
        np.testing.assert_allclose(
            wall.GetOutputPort("tool_tip_force").Eval(context), force, rtol=1e-9, atol=1e-9
        )
        np.testing.assert_allclose(
            wall.GetOutputPort("contact_joint_torque").Eval(context),
            J.T @ force,
            rtol=1e-9,
            atol=1e-9,
        )
        in_contact += depth > 0
    assert in_contact >= 10


STAGED = {  # the contours whose frame is staged, and one that keeps a single stage
    **{name: contour for name, (contour, _) in CURVED.items()},
    "polyline": FilletedPolyline(
        points=[[0.5, 0.1], [0.5, 0.3], [0.55, 0.4], [0.4, 0.5]], fillet_radius=0.02
    ),
    "turned sine": SineWall(
        amplitude=0.01, wavelength=0.15, phase=0.3, origin=[0.5, 0.1], angle=0.2
    ),
    "polynomial": PolynomialWall(coefficients=[0.0, 0.1, 1.0], origin=[0.5, 0.3]),
}


@pytest.mark.parametrize("name", sorted(STAGED))
def test_the_staged_frame_is_bit_for_bit_the_contours_frame(name):
    # The (δ, n) the law receives against surface.frame(x, y) as one Expression, both
    # evaluated by Drake at the tip_kinematics' (x, y): staging only passes values on.
    params = WallParameters(contour=STAGED[name])
    wall = WallContact(l1=L1, l2=L2, params=params)
    context = wall.CreateDefaultContext()
    kinematics, law_input = (wall.GetSubsystemByName(n) for n in ("tip_kinematics", "law_input"))
    X, Y = Variable("x"), Variable("y")
    frame = params.geometry().frame(Expression(X), Expression(Y))
    rng = np.random.default_rng(3)
    for _ in range(200):
        x, y = rng.uniform(0.42, 0.6), rng.uniform(0.1, 0.5)
        if math.hypot(x, y) > 0.66:  # out of reach
            continue
        q = inverse_kinematics(x, y, L1, L2, -1)
        wall.GetInputPort("arm_state").FixValue(context, [*q, *rng.uniform(-0.5, 0.5, 2)])
        x, y = kinematics.get_output_port().Eval(kinematics.GetMyContextFromRoot(context))[:2]
        staged = law_input.get_output_port().Eval(law_input.GetMyContextFromRoot(context))[:3]
        env = {X: x, Y: y}
        inline = [frame.penetration.Evaluate(env), *(n.Evaluate(env) for n in frame.normal)]
        np.testing.assert_array_equal(staged, inline)


@pytest.mark.parametrize("friction", [0.0, 0.3])
def test_the_force_outputs_zeros_are_positive(friction):
    # As the matrix gains that once split (F_N, F) gave them: F_N·n_x = −0.0 out of
    # contact on the thesis wall (n_x = −1), and at rest F_t = −0.0 in contact.
    params = WallParameters(friction_coefficient=friction)
    for tip in ((0.47, 0.2), (0.501, 0.2)):  # off the wall, 1 mm in; at rest
        wall, context = _wall_at(params, inverse_kinematics(*tip, L1, L2), (0.0, 0.0))
        force = wall.GetOutputPort("tool_tip_force").Eval(context)
        F_N = wall.GetOutputPort("normal_contact_force").Eval(context)
        values = np.concatenate([force, F_N])
        assert (values == 0.0).any() and not np.signbit(values[values == 0.0]).any()


@pytest.mark.parametrize("exponent", [1.0, 1.5, 2.0])
def test_hunt_crossley_against_its_closed_form(exponent):
    """F_N = k·δⁿ·(1 + α·δ̇) in contact, 0 out of it, never a pull (docs/model.md §18.4)."""
    law = HuntCrossley(stiffness=3e6, exponent=exponent, damping=2.0)
    wall = LineGeometry(THESIS_WALL)
    for depth, rate in [(1e-4, 0.0), (2e-4, 0.05), (3e-4, -0.3), (1e-4, -1.0), (-1e-4, 0.1)]:
        # On the wall x = 0.5 (solid beyond, n = (−1, 0)): δ = x − 0.5, δ̇ = vx.
        F_N = wall_normal_force(wall, K, KB, 0.5 + depth, 0.2, rate, 0.0, law).Evaluate()
        closed = 3e6 * depth**exponent * (1.0 + 2.0 * rate) if depth > 0 else 0.0
        assert F_N == pytest.approx(max(closed, 0.0), rel=1e-12, abs=1e-12)


def test_hunt_crossley_in_the_wall_system():
    """The WallContact system's F_N with law = HuntCrossley is the closed form at a state."""
    params = WallParameters(law=HuntCrossley())
    wall = WallContact(l1=L1, l2=L2, params=params)
    context = wall.CreateDefaultContext()
    q1, q2 = inverse_kinematics(0.5002, 0.35, L1, L2, -1)
    J = np.array(
        [
            [-L1 * math.sin(q1) - L2 * math.sin(q1 + q2), -L2 * math.sin(q1 + q2)],
            [L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L2 * math.cos(q1 + q2)],
        ]
    )
    qdot = np.linalg.solve(J, [0.01, 0.0])  # δ̇ = ẋ = 1 cm/s
    wall.get_input_port().FixValue(context, [q1, q2, *qdot])
    F_N = wall.GetOutputPort("normal_contact_force").Eval(context)[0]
    law = params.law
    assert F_N == pytest.approx(law.stiffness * 2e-4**law.exponent * (1 + law.damping * 0.01))
