"""The generic planar arm (systems/planar_arm.py, docs/model.md §17): kinematics against
the plant's own CalcPointsPositions, the SCARA's closed form, IK, and bad URDFs."""

import math

import numpy as np
import pytest
from pydrake import symbolic

from contour_tracking.systems.kinematics import tool_tip_position_and_jacobian
from contour_tracking.systems.planar_arm import (
    THREE_LINK,
    LinkParameters,
    UrdfArm,
    chain_inverse_kinematics,
    load_arm,
    planar_chain_urdf,
)
from contour_tracking.systems.scara_arm import ArmParameters, arm_urdf
from contour_tracking.urdf import PLANAR_3LINK_URDF, SCARA_ARM_URDF

FOUR_LINK = (*THREE_LINK, LinkParameters(0.1, 0.5, 0.05, 0.001, 0.001, 0.05, 5.0))


def _file(tmp_path, text, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def _four_link_with_a_prismatic_and_offsets(tmp_path):
    """4 joints: the third prismatic along the link, the second joint's origin turned
    and lifted in z, so every kind of step is exercised."""
    head, joint3 = planar_chain_urdf(FOUR_LINK).split('<joint name="joint3" type="continuous">')
    joint3 = joint3.replace('<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>', 1)
    text = (head + '<joint name="joint3" type="prismatic">' + joint3).replace(
        '<origin xyz="0.35 0 0"/>', '<origin xyz="0.35 0.02 0.1" rpy="0 0 0.3"/>'
    )
    return _file(
        tmp_path,
        text.replace('<limit effort="15.0"/>', '<limit effort="15.0" lower="-1" upper="1"/>'),
    )


def _plant_tip(model, q):
    plant = model.plant
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    tool = plant.GetFrameByName("tool_tip")
    return plant.CalcPointsPositions(context, tool, np.zeros(3), plant.world_frame())[:2, 0]


@pytest.mark.parametrize("links", ["three", "four"])
def test_tip_and_jacobian_match_the_plants_points_and_their_finite_differences(tmp_path, links):
    path = (
        str(PLANAR_3LINK_URDF)
        if links == "three"
        else _four_link_with_a_prismatic_and_offsets(tmp_path)
    )
    model = load_arm(UrdfArm(path=path))
    n = model.chain.n
    assert n == (3 if links == "three" else 4)
    rng = np.random.default_rng(7)
    h = 1e-6
    for _ in range(20):
        q = rng.uniform(-math.pi, math.pi, n)
        (x, y), J = model.chain.tip_and_jacobian(q.tolist())
        np.testing.assert_allclose([x, y], _plant_tip(model, q), atol=1e-12)
        fd = np.column_stack(
            [
                (_plant_tip(model, q + h * e) - _plant_tip(model, q - h * e)) / (2 * h)
                for e in np.eye(n)
            ]
        )
        np.testing.assert_allclose(np.array(J), fd, atol=1e-8)


def test_the_generic_chain_equals_the_scaras_closed_form_to_1e_12():
    chain = load_arm(UrdfArm(path=str(SCARA_ARM_URDF))).chain
    rng = np.random.default_rng(3)
    l1, l2 = ArmParameters().l1, ArmParameters().l2
    for q1, q2 in rng.uniform(-math.pi, math.pi, (50, 2)):
        (x, y), J = chain.tip_and_jacobian([q1, q2])
        (xs, ys), Js = tool_tip_position_and_jacobian(q1, q2, l1, l2)
        np.testing.assert_allclose([x, y], [xs, ys], atol=1e-12)
        np.testing.assert_allclose(J, Js, atol=1e-12)


def test_numpy_and_symbolic_forms_agree_with_the_floats():
    chain = load_arm(UrdfArm(path=str(PLANAR_3LINK_URDF))).chain
    q = np.random.default_rng(1).uniform(-2, 2, (10, 3))
    (xa, ya), Ja = chain.tip_and_jacobian(list(q.T))
    variables = [symbolic.Variable(f"q{i}") for i in range(3)]
    (xs, ys), Js = chain.tip_and_jacobian([symbolic.Expression(v) for v in variables])
    for row in range(10):
        (x, y), J = chain.tip_and_jacobian(q[row].tolist())
        env = dict(zip(variables, q[row], strict=True))
        assert xa[row] == pytest.approx(x, abs=1e-14) and ya[row] == pytest.approx(y, abs=1e-14)
        assert xs.Evaluate(env) == pytest.approx(x, abs=1e-14)
        assert np.allclose([[e.Evaluate(env) for e in r] for r in Js], J, atol=1e-14)
        assert np.allclose([[a[row] for a in r] for r in Ja], J, atol=1e-14)


def test_inverse_kinematics_reaches_the_tip_near_the_preference():
    model = load_arm(UrdfArm(path=str(PLANAR_3LINK_URDF)))
    preference = [0.2, -1.2, -0.8]
    q = chain_inverse_kinematics(model.chain, (0.47, 0.35), preference)
    (x, y), _ = model.chain.tip_and_jacobian(q)
    assert math.hypot(x - 0.47, y - 0.35) < 1e-10
    assert np.sign(q[1]) == -1 and np.sign(q[2]) == -1  # the elbows keep their preference
    with pytest.raises(ValueError, match="out of the arm's reach"):
        chain_inverse_kinematics(model.chain, (0.9, 0.0), preference)


def _error(arm):
    errors = arm.errors("arm")
    assert len(errors) == 1
    return str(errors[0])


def test_bad_urdfs_get_one_line_naming_the_part(tmp_path):
    good = planar_chain_urdf(THREE_LINK)
    cases = {
        "off the plane": (
            good.replace('<axis xyz="0 0 1"/>', '<axis xyz="1 0 0"/>', 1),
            "joint 'joint1': a revolute axis must be ±z",
        ),
        "no effort": (
            good.replace('<limit effort="50.0"/>', ""),
            "joint 'joint2' has no effort limit",
        ),
        "bad mass": (
            good.replace('<mass value="3.5"/>', '<mass value="-3.5"/>'),
            "link 'link2': mass -3.5 kg, must be > 0",
        ),
        "bad inertia": (
            good.replace('<inertia ixx="0.025"', '<inertia ixx="-1"'),
            "link 'link2': inertia's principal moments [-1.0, 0.025, 0.025]",
        ),
        "no parse": ("<robot name='x'><link", "does not parse"),
    }
    for name, (text, expected) in cases.items():
        message = _error(UrdfArm(path=_file(tmp_path, text, f"{name}.urdf")))
        assert message.startswith("arm.path = ") and expected in message, (name, message)
        assert "\n" not in message, name
    assert _error(UrdfArm(path="planar_3link.urdf", tool_frame="wrist")) == (
        "arm.tool_frame = 'wrist': must be a frame of planar_3link.urdf"
    )
    assert "arm.plane = 'upright'" in _error(UrdfArm(path=str(PLANAR_3LINK_URDF), plane="upright"))
    assert "3 numbers" in _error(UrdfArm(path=str(PLANAR_3LINK_URDF), posture=[0.0]))


def test_the_shipped_3link_urdf_is_what_its_generator_writes():
    assert PLANAR_3LINK_URDF.read_text() == planar_chain_urdf(THREE_LINK, "planar_3link")
    assert arm_urdf(ArmParameters()) == SCARA_ARM_URDF.read_text()
