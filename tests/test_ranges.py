"""The second pass's ranges (issue 23) beyond the catalogue's command lines: what a
steep wall costs to invert, and the polyline's crossing test."""

import math

import pytest

from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.stiffness import time_constants
from contour_tracking.diagrams.validation import MIN_MAX_STEP
from contour_tracking.systems.contour import FilletedPolyline, SineWall


def test_a_steep_wall_is_inverted_without_integrating_far_beyond_the_point():
    # Slope 31, s = 7 m at v = 0.35 m: Newton from v = s overshot to v ≈ −126 m and
    # integrated 2·10⁵ panels; kept between 0 and s, the table stops at s's panel.
    surface = SineWall(amplitude=0.05, wavelength=0.01).geometry()
    s = surface.frame(0.5, 0.35).s
    x, y = surface.point_at(s)
    assert math.isclose(y, 0.35, abs_tol=1e-9) and math.isclose(x, 0.5, abs_tol=1e-9)
    assert max(abs(k) for k in surface.arc_length.table) <= s / (0.01 / 16) + 1


@pytest.mark.parametrize(
    "points, crossing",
    [
        ([[0, 0], [0, 1], [1, 0.5], [-1, 0.5]], "points[3]"),  # back across the first
        ([[0, 0], [0, 1], [1, 1], [0.5, 1]], None),  # doubles back: its own error
        ([[0, 0], [0, 1], [1, 1], [1, 0], [0, 0]], "points[4]"),  # closed: meets the start
    ],
)
def test_a_polyline_that_crosses_itself_is_refused(points, crossing):
    errors = FilletedPolyline(points=points, fillet_radius=0.01).errors("p")
    if crossing is None:
        assert errors and "cross" not in str(errors[0])
    else:
        assert errors and str(errors[0]).startswith(f"p.{crossing} = ")
        assert "does not cross segment 0" in str(errors[0])


def test_the_time_constants_of_every_shipped_scenario_are_above_the_smallest_step():
    # What the stiffness check reads; the thesis's fastest is the elbow's Coulomb slope.
    for name in ("thesis_ch3", "circle_convex", "sine_wall"):
        fastest = time_constants(load_scenario(name), MIN_MAX_STEP)[0]
        assert fastest.path == "friction.Fc2" and fastest.tau > 40 * MIN_MAX_STEP


def test_the_stiffness_limit_is_the_value_at_the_smallest_step():
    with pytest.raises(ScenarioError) as refused:
        load_scenario("thesis_ch3", ["wall.k_wall=1e12"])
    error = refused.value.errors[0]
    limit = float(error.allowed.removeprefix("<= "))
    load_scenario("thesis_ch3", [f"wall.k_wall={0.99 * limit}"])  # just inside: accepted
