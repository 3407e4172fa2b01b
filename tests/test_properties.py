"""Properties over random inputs: fuzzy inference, wall force, scenario validation."""

import copy
import functools
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from diagrams.scenario import ScenarioError, load_scenario
from diagrams.validation import (
    ABSENT,
    RULES,
    Bound,
    Choice,
    Pair,
    field_value,
    validate_scenario,
)
from systems.fuzzy_tuner import FuzzyRules, MembershipCorners, fuzzy_gain_change, mu_big, mu_small
from systems.wall_contact import WallLine, wall_normal_force

# Few examples, no deadline (the machine may be busy), no example database on disk.
PROPERTY = settings(max_examples=60, deadline=None, database=None)

finite = functools.partial(st.floats, allow_nan=False, allow_infinity=False)


@st.composite
def corners(draw):
    small = draw(finite(min_value=-1e3, max_value=1e3))
    width = draw(finite(min_value=1e-3, max_value=1e3))
    return MembershipCorners(small, small + width)


rules = st.builds(FuzzyRules, *(finite(min_value=0.0, max_value=100.0) for _ in range(4)))


def rule_values(r: FuzzyRules) -> list[float]:
    return [r.dK_SS, r.dK_SB, r.dK_BS, r.dK_BB]


# --- Fuzzy inference (eq. 4.3, figures 4.1-4.2) -------------------------------------------


@PROPERTY
@given(corners(), finite(min_value=-1e4, max_value=1e4))
def test_memberships_lie_in_unit_interval_and_are_complementary(c, x):
    small, big = mu_small(x, c), mu_big(x, c)
    assert 0.0 <= small <= 1.0 and 0.0 <= big <= 1.0
    assert small + big == pytest.approx(1.0, abs=1e-12)


@PROPERTY
@given(
    corners(),
    corners(),
    rules,
    finite(min_value=0.0, max_value=1e4),
    finite(min_value=0.0, max_value=1e4),
)
def test_gain_change_lies_between_the_smallest_and_largest_rule(e_c, g_c, r, error, gamma):
    dK = fuzzy_gain_change(error, gamma, e_c, g_c, r)
    tol = 1e-12 * (1.0 + max(rule_values(r)))
    assert min(rule_values(r)) - tol <= dK <= max(rule_values(r)) + tol


@st.composite
def near_a_corner(draw, c: MembershipCorners):
    """A point within two widths of one of the corners, and a step ε ≤ one width."""
    corner = draw(st.sampled_from([c.small, c.big]))
    width = c.big - c.small
    x = corner + width * draw(finite(min_value=-2.0, max_value=2.0))
    return x, width * draw(finite(min_value=1e-9, max_value=1.0))


@PROPERTY
@given(corners(), corners(), rules, st.data())
def test_gain_change_is_lipschitz_across_the_corners(e_c, g_c, r, data):
    # ΔK = μ_E·A + (1 − μ_E)·B with A, B weighted means of rule values, so
    # |∂ΔK/∂μ_E| = |A − B| ≤ spread = max rule − min rule; μ_E is piecewise linear with
    # slope at most 1/(big − small). Hence L_E = spread / (big_E − small_E), and alike in Γ.
    spread = max(rule_values(r)) - min(rule_values(r))
    tol = 1e-9 * (1.0 + max(rule_values(r)))
    e, eps_e = data.draw(near_a_corner(e_c))
    g, eps_g = data.draw(near_a_corner(g_c))
    dK = fuzzy_gain_change(e, g, e_c, g_c, r)
    step_e = fuzzy_gain_change(e + eps_e, g, e_c, g_c, r) - dK
    step_g = fuzzy_gain_change(e, g + eps_g, e_c, g_c, r) - dK
    assert abs(step_e) <= spread / (e_c.big - e_c.small) * eps_e + tol
    assert abs(step_g) <= spread / (g_c.big - g_c.small) * eps_g + tol


# --- Wall force (eq. 3.2.15-3.2.17) ---------------------------------------------------------


@st.composite
def walls(draw):
    point = (draw(finite(min_value=-2, max_value=2)), draw(finite(min_value=-2, max_value=2)))
    angle = draw(finite(min_value=-math.pi, max_value=math.pi))
    scale = draw(finite(min_value=1e-3, max_value=1e3))
    line = WallLine.from_point_normal(point, (scale * math.cos(angle), scale * math.sin(angle)))
    k_wall = draw(finite(min_value=0.0, max_value=1e7))  # N/m
    k_b_wall = draw(finite(min_value=0.0, max_value=1e4))  # N·s/m
    return line, k_wall, k_b_wall


coordinate = finite(min_value=-3.0, max_value=3.0)  # m
speed = finite(min_value=-10.0, max_value=10.0)  # m/s


@PROPERTY
@given(walls(), coordinate, coordinate, speed, speed)
def test_wall_never_pulls_and_is_silent_off_the_wall(wall, x, y, vx, vy):
    line, k_wall, k_b_wall = wall
    force = wall_normal_force(line, k_wall, k_b_wall, x, y, vx, vy).Evaluate()
    assert force >= 0.0
    if line.penetration(x, y) <= 0.0:
        assert force == 0.0


@PROPERTY
@given(
    walls(),
    finite(min_value=-1.0, max_value=1.0),
    finite(min_value=0.0, max_value=0.05),
    finite(min_value=0.0, max_value=0.05),
    speed,
    speed,
)
def test_wall_force_does_not_fall_with_depth(wall, along, d1, d2, vx, vy):
    line, k_wall, k_b_wall = wall
    (px, py), (nx, ny), (tx, ty) = line.point, line.outward_normal, line.tangent
    shallow, deep = sorted((d1, d2))

    def force(depth):  # at `depth` [m] inside the solid, same place along the wall
        x, y = px + along * tx - depth * nx, py + along * ty - depth * ny
        return wall_normal_force(line, k_wall, k_b_wall, x, y, vx, vy).Evaluate()

    assert force(shallow) <= force(deep) + 1e-9 * (1.0 + force(deep))


# --- Validation: out of range always gives the clear error ---------------------------------

THESIS_CH3 = load_scenario("thesis_ch3")
THESIS_CH4 = load_scenario("thesis_ch4")
POINT_NORMAL_WALL = load_scenario("thesis_ch3", ["wall.line=!PointNormalLine {}"])


def with_value(bases, path: str, value):
    """A copy of the first scenario in `bases` that has the field `path`, set to `value`."""
    base = next(b for b in bases if field_value(b, path) is not ABSENT)
    scenario = copy.deepcopy(base)
    *parents, name = path.split(".")
    obj = functools.reduce(getattr, parents, scenario)
    setattr(obj, name, value)
    return scenario


def out_of_range(rule):
    """Values `rule` must refuse."""
    if isinstance(rule, Bound):
        below = finite(min_value=-1e12, max_value=rule.lower).filter(
            lambda v: not (v > rule.lower if rule.strict else v >= rule.lower)
        )
        return below | st.sampled_from([math.nan, -math.inf])
    if isinstance(rule, Choice):
        if all(isinstance(o, int) for o in rule.options):
            return st.integers(-(10**6), 10**6).filter(lambda v: v not in rule.options)
        return st.text(max_size=12).filter(lambda v: v not in rule.options)
    if isinstance(rule, Pair):
        return st.lists(finite(min_value=0.0, max_value=1.0), max_size=5).filter(
            lambda v: len(v) != 2
        )
    raise TypeError(rule)


@st.composite
def bad_field(draw):
    rule = draw(st.sampled_from(RULES))
    return rule.path, draw(out_of_range(rule))


@PROPERTY
@given(bad_field())
def test_an_out_of_range_field_gives_the_validation_error_naming_it(bad):
    path, value = bad
    scenario = with_value([THESIS_CH3, POINT_NORMAL_WALL], path, value)
    with pytest.raises(ScenarioError) as error:  # any other exception fails the test
        validate_scenario(scenario)
    assert str(error.value).startswith(f"{path} = ")


# Fields whose range the systems' own validators check (diagrams/validation.py, step 3):
# (field, values out of its range, the path the message starts with).
negative = finite(min_value=-1e12, max_value=-1e-12)
non_positive = finite(min_value=-1e12, max_value=0.0)
DELEGATED = [
    ("controller.period", non_positive, "controller.period = "),
    ("controller.derivative.cutoff", non_positive, "controller.derivative.cutoff = "),
    ("references.cruise_speed", non_positive, "references.cruise_speed = "),
    ("references.accel_time", non_positive, "references.accel_time = "),
    ("references.distance", non_positive, "references.distance = "),
    ("feedforward.learning_rate", negative, "feedforward.learning_rate = "),
    ("feedforward.period", non_positive, "feedforward.period = "),
    ("feedforward.rules.dK_SS", negative, "feedforward.rules.dK_SS = "),
    ("feedforward.rules.dK_BB", negative, "feedforward.rules.dK_BB = "),
    (
        "feedforward.gamma_corners.small",
        finite(min_value=200.0, max_value=1e12),
        "feedforward.gamma_corners: ",
    ),
    (
        "feedforward.force_error_corners.big",
        finite(min_value=-1e12, max_value=0.1),
        "feedforward.force_error_corners: ",
    ),
]


@PROPERTY
@given(st.sampled_from(DELEGATED).flatmap(lambda d: st.tuples(st.just(d[0]), d[1], st.just(d[2]))))
def test_a_field_checked_by_its_system_is_reported_with_its_scenario_path(bad):
    path, value, reported = bad
    scenario = with_value([THESIS_CH4], path, value)
    with pytest.raises(ScenarioError) as error:
        validate_scenario(scenario)
    assert str(error.value).startswith(reported)


@PROPERTY
@given(bad_field().filter(lambda bad: isinstance(bad[1], float) and math.isfinite(bad[1])))
def test_an_out_of_range_override_fails_on_load(bad):
    path, value = bad
    with pytest.raises(ScenarioError, match=f"^{re.escape(path)} = "):
        load_scenario("thesis_ch3", [f"{path}={value!r}"])
