"""A curved wall in the closed loop: the hybrid controller takes the contour's frame at
the measured tip (the known frame), the wall law presses along the contour's normal, and
circle_convex keeps contact along the disc. (The thesis line's numbers are held
unchanged by tests/test_reproduction_unchanged.py.)"""

import math

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.contour import Circle
from contour_tracking.systems.hybrid_controller import HybridController, HybridControllerParameters
from contour_tracking.systems.port_layout import NamedPorts

L1, L2 = 0.4, 0.28  # m
CENTRE, R = (0.6, 0.3), 0.1  # m, circle_convex's disc


def test_the_controller_takes_the_discs_frame_at_the_measured_tip():
    disc = Circle(centre=list(CENTRE), radius=R, solid="disc", start_angle=math.pi)
    system = NamedPorts(
        HybridController(l1=L1, l2=L2, wall=disc.geometry(), params=HybridControllerParameters())
    )
    context = system.CreateDefaultContext()
    q = (0.45, -0.9)  # rad, at rest; the tip is then off the disc, up and to the left
    system.GetInputPort("arm_state").FixValue(context, [*q, 0.0, 0.0])
    # By hand: the tip, the disc's outward normal there, the tangent n turned clockwise,
    # and the arc length from the start angle π, turned clockwise (along t = n turned
    # clockwise).
    s1, c1 = math.sin(q[0]), math.cos(q[0])
    s12, c12 = math.sin(q[0] + q[1]), math.cos(q[0] + q[1])
    x, y = L1 * c1 + L2 * c12, L1 * s1 + L2 * s12
    J = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    n = np.array([x - CENTRE[0], y - CENTRE[1]]) / math.hypot(x - CENTRE[0], y - CENTRE[1])
    # The sensed force: 4 N along that normal, and 1 N along the tangent, which the
    # controller's F_N = F·n must not see.
    t = np.array([n[1], -n[0]])
    system.GetInputPort("force_measured").FixValue(context, 4.0 * n + 1.0 * t)
    system.GetInputPort("references").FixValue(context, [10.0, 0.0, 0.02])
    system.GetInputPort("feedforward_gains").FixValue(context, [1.5, 1.5])
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    s = R * ((math.pi - math.atan2(n[1], n[0]) + math.pi) % (2 * math.pi) - math.pi)  # [−πR, πR)
    e_F, e_s = 10.0 - 4.0, 0.02 - s
    u_F = 2.0 * e_F  # k_Pf, no derivative at the first sample
    f_n = u_F + 1.5 * 10.0  # into the solid, along −n
    errors = system.GetOutputPort("tracking_errors").Eval(context)
    assert errors[1] == pytest.approx(e_F, abs=1e-12)
    assert errors[2] == pytest.approx(e_s, abs=1e-12)
    torque = system.GetOutputPort("joint_torque_command").Eval(context)
    assert torque == pytest.approx(J.T @ (-f_n * n), abs=1e-9)  # ref_t = 0, at rest: f_t = 0
    assert abs(n @ np.array([-1.0, 0.0])) < 0.99  # not the thesis wall's normal


@pytest.fixture(scope="module")
def circle_run():
    scenario = load_scenario("circle_convex")
    return scenario, simulate(scenario).logs


def test_circle_convex_keeps_contact_along_the_disc(circle_run):
    scenario, logs = circle_run
    metrics = compute_metrics(logs)
    assert metrics["status"] == "ok"
    after = logs["t"] >= metrics["window"][0]
    # On the disc: pressed in by about F_N / k_wall = 0.1 mm, never lifted off.
    depth = R - np.hypot(logs["x"] - CENTRE[0], logs["y"] - CENTRE[1])
    assert np.all(depth[after] > 0.0) and np.all(depth[after] < 1e-3)
    # The force loop holds the 10 N reference as on the thesis wall.
    assert 8.0 < metrics["normal_force"]["min"] and metrics["normal_force"]["max"] < 14.0


def test_the_tool_slides_the_references_arc_length_round_the_disc(circle_run):
    _, logs = circle_run
    # The arc length from the start angle, computed here from the tip's angle on the disc,
    # in [−πR, πR): the tool lands a little behind the start, at s < 0, and e_s does not
    # jump by a turn there.
    angle = np.arctan2(logs["y"] - CENTRE[1], logs["x"] - CENTRE[0])
    s = R * ((2 * math.pi - angle) % (2 * math.pi) - math.pi)
    assert s.min() < 0.0
    end = logs["t"] >= 8.0
    assert logs["s_ref"][-1] == pytest.approx(0.05)  # the 5 cm move, done by t = 6 s
    assert np.all(np.abs(s[end] - logs["s_ref"][end]) < 0.012)  # within the thesis's band
    np.testing.assert_allclose(logs["s"], s, atol=1e-12)  # the logged s is that arc length
    np.testing.assert_allclose(logs["e_s"], logs["s_ref"] - s, atol=1e-12)
    # The reference's 29° of arc, less the ~1 cm lag: the tip went round the disc.
    assert np.degrees(math.pi - angle[-1]) > 20.0


@pytest.mark.parametrize(
    ("name", "depth_of"),
    [
        # the hole's solid is outside it: penetration = |p − o| − R
        ("circle_concave", lambda x, y: np.hypot(x - 0.4, y - 0.3) - 0.1),
        # the 30° line: penetration = (point − p)·n
        (
            "inclined_line",
            lambda x, y: (0.5 - x) * -math.cos(math.pi / 6) + (0.35 - y) * math.sin(math.pi / 6),
        ),
    ],
)
def test_the_other_shipped_contours_keep_contact(name, depth_of):
    logs = simulate(load_scenario(name)).logs
    metrics = compute_metrics(logs)
    assert metrics["status"] == "ok"
    after = logs["t"] >= metrics["window"][0]
    depth = depth_of(logs["x"], logs["y"])
    assert np.all(depth[after] > 0.0) and np.all(depth[after] < 1e-3)
    assert logs["s_ref"][-1] == pytest.approx(logs["s_ref"][0] + 0.05)  # the 5 cm move
    assert abs(logs["e_s"][-1]) < 0.03  # the tool got there, along the contour


def test_the_sine_wall_keeps_contact_over_its_ripple():
    logs = simulate(load_scenario("sine_wall")).logs
    metrics = compute_metrics(logs)
    assert metrics["status"] == "ok"
    after = logs["t"] >= metrics["window"][0]
    # First-order depth into x > 0.5 + 0.005·sin(2π·y/0.2), written out here.
    slope = 0.005 * 2 * math.pi / 0.2 * np.cos(2 * math.pi * logs["y"] / 0.2)
    depth = (logs["x"] - 0.5 - 0.005 * np.sin(2 * math.pi * logs["y"] / 0.2)) / np.sqrt(
        1 + slope**2
    )
    assert np.all(depth[after] > 0.0) and np.all(depth[after] < 1e-3)


def test_the_tool_goes_round_the_filleted_corner():
    logs = simulate(load_scenario("corner_fillet")).logs
    metrics = compute_metrics(logs)
    assert metrics["status"] == "ok"
    # The fillet: centre (0.52, 0.33) inside the solid's corner, radius 2 cm, from
    # (0.5, 0.33) (the first face's normal, 180°) to (0.52, 0.35) (the top face's, 90°).
    dx, dy = logs["x"][-1] - 0.52, logs["y"][-1] - 0.33
    assert abs(math.hypot(dx, dy) - 0.02) < 1e-3  # on the arc, pressed in a little
    assert 180.0 - math.degrees(math.atan2(dy, dx)) > 45.0  # most of the way round it
