"""Properties over random inputs: fuzzy inference, wall force, scenario validation."""

import copy
import dataclasses
import functools
import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydrake.systems.analysis import GetIntegrationSchemes

from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.validation import validate_scenario
from contour_tracking.systems.contour import LineGeometry
from contour_tracking.systems.fuzzy_tuner import (
    FuzzyRules,
    MembershipCorners,
    fuzzy_gain_change,
    mu_big,
    mu_small,
)
from contour_tracking.systems.wall_contact import wall_normal_force
from contour_tracking.systems.wall_line import WallLine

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
    force = wall_normal_force(LineGeometry(line), k_wall, k_b_wall, x, y, vx, vy).Evaluate()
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
        return wall_normal_force(LineGeometry(line), k_wall, k_b_wall, x, y, vx, vy).Evaluate()

    assert force(shallow) <= force(deep) + 1e-9 * (1.0 + force(deep))


# --- Validation: out of range always gives the clear error ---------------------------------

THESIS_CH3 = load_scenario("thesis_ch3")
THESIS_CH4 = load_scenario("thesis_ch4")
POINT_NORMAL_WALL = load_scenario("thesis_ch3", ["wall.line=!PointNormalLine {}"])
BASES = [THESIS_CH3, THESIS_CH4, POINT_NORMAL_WALL]
MISSING = object()


def has_field(scenario, path: str) -> bool:
    obj = scenario
    for name in path.split("."):
        obj = getattr(obj, name, MISSING)
    return obj is not MISSING


def with_value(path: str, value):
    """A copy of the first of BASES that has the field `path`, set to `value`."""
    scenario = copy.deepcopy(next(b for b in BASES if has_field(b, path)))
    *parents, name = path.split(".")
    setattr(functools.reduce(getattr, parents, scenario), name, value)
    return scenario


def reported(scenario) -> list[str]:
    """The paths of the errors validate_scenario reports, [] if it accepts `scenario`."""
    try:
        validate_scenario(scenario)
    except ScenarioError as error:  # any other exception fails the test
        assert str(error).startswith(str(error.errors[0]))
        return [e.path for e in error.errors]
    return []


non_finite = st.sampled_from([math.nan, math.inf, -math.inf])
below_zero = finite(min_value=-1e12, max_value=-1e-12) | non_finite
zero_or_below = finite(min_value=-1e12, max_value=0.0) | non_finite
not_a_pair = st.lists(finite(min_value=0.0, max_value=1.0), max_size=5).filter(
    lambda v: len(v) != 2
)
not_a_side = st.integers(-(10**6), 10**6).filter(lambda v: v not in (1, -1))
# (field, values out of its range, the field the error names): the ranges of the
# docstring of diagrams/validation.py.
OUT_OF_RANGE = [
    *[(f"arm.{n}", zero_or_below, None) for n in ("m1", "m2", "I1", "I2", "l1", "l2")],
    *[(f"arm.{n}", zero_or_below, None) for n in ("tau1_max", "tau2_max")],
    *[(f"arm.{n}", below_zero, None) for n in ("J1", "J2", "B1", "B2")],
    ("plant.time_step", below_zero, None),
    ("wall.k_wall", below_zero, None),
    ("wall.k_b_wall", below_zero, None),
    ("wall.line.solid_side", not_a_side, None),
    ("wall.line.point", not_a_pair, None),
    ("wall.line.normal", not_a_pair, None),
    ("friction.Fc1", below_zero, None),
    ("friction.Fc2", below_zero, None),
    ("friction.velocity_scale", zero_or_below, None),
    *[(f"controller.k_{n}", below_zero, None) for n in ("Pf", "If", "Df", "Pv", "Iv", "Dv")],
    ("controller.period", zero_or_below, None),
    ("controller.derivative.cutoff", zero_or_below, None),
    ("references.normal_force", below_zero, None),
    *[(f"references.{n}", zero_or_below, None) for n in ("cruise_speed", "distance")],
    *[(f"references.{n}", below_zero, None) for n in ("accel_time", "decel_time")],  # 0: a jump
    ("feedforward.learning_rate", below_zero, None),
    *[(f"feedforward.rules.dK_{n}", below_zero, None) for n in ("SS", "SB", "BS", "BB")],
    ("feedforward.initial_gains", not_a_pair, None),
    ("feedforward.velocity_gain_error", st.text(max_size=12), None),
    ("feedforward.gamma_corners.small", finite(min_value=200.0, max_value=1e12), None),
    (
        "feedforward.force_error_corners.big",
        finite(min_value=-1e12, max_value=0.1),
        "feedforward.force_error_corners.small",
    ),
    ("start.tip", not_a_pair, None),
    ("start.elbow_sign", not_a_side, None),
    ("duration", zero_or_below, None),
    ("simulator.accuracy", zero_or_below, None),
    ("simulator.max_step_size", zero_or_below, None),
    ("simulator.target_realtime_rate", below_zero, None),
    (
        "simulator.integration_scheme",
        st.text(max_size=12).filter(lambda v: v not in GetIntegrationSchemes()),
        None,
    ),
]


@PROPERTY
@given(st.sampled_from(OUT_OF_RANGE).flatmap(lambda f: st.tuples(st.just(f), f[1])))
def test_a_field_out_of_range_is_the_one_error_reported(bad):
    (path, _, named), value = bad
    if path == "feedforward.velocity_gain_error" and value in ("position", "velocity"):
        return
    assert reported(with_value(path, value)) == [named or path]


@PROPERTY
@given(
    st.sampled_from(OUT_OF_RANGE)
    .flatmap(lambda f: st.tuples(st.just(f), f[1]))
    .filter(lambda bad: isinstance(bad[1], float) and math.isfinite(bad[1]))
)
def test_an_out_of_range_override_fails_on_load(bad):
    (path, _, named), value = bad
    name = "thesis_ch4" if path.startswith("feedforward.") else "thesis_ch3"
    with pytest.raises(ScenarioError, match=f"^{re.escape(named or path)} = "):
        load_scenario(name, [f"{path}={value!r}"])


def float_paths(obj, path=""):
    """The path of every float in `obj` (dataclasses, Drake's structs, lists)."""
    if dataclasses.is_dataclass(obj) or hasattr(type(obj), "__fields__"):
        fields = dataclasses.fields(obj) if dataclasses.is_dataclass(obj) else obj.__fields__
        for name in (f.name for f in fields):
            yield from float_paths(getattr(obj, name), f"{path}.{name}" if path else name)
    elif isinstance(obj, list):
        for i, item in enumerate(obj):
            yield from float_paths(item, f"{path}[{i}]")
    elif isinstance(obj, float):
        yield path


@pytest.mark.parametrize("base", BASES, ids=["thesis_ch3", "thesis_ch4", "point_normal_wall"])
@pytest.mark.parametrize("value", [math.nan, math.inf])
def test_every_number_of_a_scenario_must_be_finite(base, value):
    wrong = {}
    for path in float_paths(base):
        scenario = copy.deepcopy(base)
        *parents, name = path.split(".")
        owner = functools.reduce(getattr, parents, scenario)
        field, _, index = name.partition("[")
        if index:  # a list item, reported by its list: "start.tip = [nan, 0.35]: ..."
            getattr(owner, field)[int(index.rstrip("]"))] = value
        else:
            setattr(owner, field, value)
        if reported(scenario) != [path.partition("[")[0]]:
            wrong[path] = reported(scenario)
    assert not wrong
