"""Contour models (docs/model.md §6) against closed forms and a separate brute-force closest point.

The references here rebuild each curve by its own construction (the fillet centres from
offset lines, the arc lengths by Simpson's rule) as pieces c(τ) with c′ and c″; the
closest point is a dense sampling refined by Newton's method on (c − p)·c′ = 0. The
solid is on the right of the direction of travel, so the reference normal is the unit
c′ turned counter-clockwise and κ_ref = −(c′ × c″)/|c′|³.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pytest
from pydrake import symbolic
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from contour_tracking.systems.contour import (
    CONTOURS,
    Circle,
    FilletedPolyline,
    PolynomialWall,
    SineWall,
    contour_geometry,
)
from contour_tracking.systems.wall_line import PointNormalLine, ThesisLine

RNG_SEED = 2013


def turned_ccw(v):
    return np.array([-v[1], v[0]])


@dataclass
class Piece:
    """A smooth piece of the curve: c, c′, c″ at τ in [lower, upper], and s of τ."""

    at: Callable
    lower: float
    upper: float
    s_of: Callable


def line_piece(start, direction, lower, upper, s_start=0.0):
    start, direction = np.asarray(start, float), np.asarray(direction, float)
    direction = direction / np.linalg.norm(direction)

    def at(tau):
        tau = np.asarray(tau, float)
        c = start[:, None] + direction[:, None] * np.atleast_1d(tau)
        ones = np.ones_like(np.atleast_1d(tau))
        return c, direction[:, None] * ones, 0.0 * c

    return Piece(at, lower, upper, lambda tau: s_start + tau)


def arc_piece(centre, radius, angle0, sense, length, s_start=0.0):
    """Unit-speed arc from angle0, counter-clockwise round the centre if sense = +1."""
    centre = np.asarray(centre, float)

    def at(tau):
        a = angle0 + sense * np.atleast_1d(np.asarray(tau, float)) / radius
        u = np.array([np.cos(a), np.sin(a)])
        return centre[:, None] + radius * u, sense * turned_ccw(u), -u / radius

    return Piece(at, 0.0, length, lambda tau: s_start + tau)


def closest(pieces, p):
    """(c, c′, c″, s) of the curve point nearest p: dense samples, then Newton steps."""
    best = None
    for piece in pieces:
        taus = np.linspace(piece.lower, piece.upper, 4001)
        c = piece.at(taus)[0]
        tau = taus[np.argmin(np.sum((c - p[:, None]) ** 2, axis=0))]
        for _ in range(30):
            c, d1, d2 = (a[:, 0] for a in piece.at(tau))
            step = (c - p) @ d1 / (d1 @ d1 + (c - p) @ d2)
            tau = min(max(tau - step, piece.lower), piece.upper)
            if abs(step) < 1e-15:
                break
        c, d1, d2 = (a[:, 0] for a in piece.at(tau))
        distance = np.linalg.norm(c - p)
        if best is None or distance < best[0]:
            best = (distance, c, d1, d2, piece.s_of(tau))
    return best[1:]


def reference_frame(pieces, p):
    """(δ, n, t, κ, s) from the brute-force closest point."""
    c, d1, d2, s = closest(pieces, p)
    t = d1 / np.linalg.norm(d1)
    n = turned_ccw(t)
    kappa = -(d1[0] * d2[1] - d1[1] * d2[0]) / np.linalg.norm(d1) ** 3
    return (c - p) @ n, n, t, kappa, s


def points_near(pieces, distance, count, rng):
    """Points up to `distance` [m] off the curve on either side, and their exact offsets."""
    points = []
    for _ in range(count):
        piece = pieces[rng.integers(len(pieces))]
        c, d1, _ = (a[:, 0] for a in piece.at(rng.uniform(piece.lower, piece.upper)))
        d = rng.uniform(-distance, distance)
        points.append(c - d * turned_ccw(d1 / np.linalg.norm(d1)))
    return points


def angle_between(a, b):
    return abs(math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1]))


# --- The shapes and their independent references --------------------------------------------


def filleted_polyline_pieces(points, r, ray):
    """Segments and arcs; each fillet centre is where the two segments' lines, moved r
    toward the inside of the turn, cross."""
    P = np.asarray(points, float)
    d = [(b - a) / np.linalg.norm(b - a) for a, b in zip(P[:-1], P[1:], strict=True)]
    ends = [(P[0], None)]  # (where a segment ends, the arc after it)
    for i in range(1, len(P) - 1):
        cross = d[i - 1][0] * d[i][1] - d[i - 1][1] * d[i][0]
        if abs(cross) < 1e-12:
            ends.append((P[i], None))
            continue
        left = math.copysign(1.0, cross)
        off_in, off_out = left * r * turned_ccw(d[i - 1]), left * r * turned_ccw(d[i])
        # P_i + off_in + λ·d_in = P_i + off_out + μ·d_out
        lam, _ = np.linalg.solve(np.column_stack([d[i - 1], -d[i]]), off_out - off_in)
        centre = P[i] + off_in + lam * d[i - 1]
        foot_in, foot_out = centre - off_in, centre - off_out
        sweep = math.acos(np.clip(off_in @ off_out / r**2, -1.0, 1.0))
        ends.append(((foot_in, foot_out), (centre, left, sweep)))
    ends.append((P[-1], None))
    pieces, s = [], 0.0
    start = P[0]
    for i, (end, arc) in enumerate(ends[1:]):
        stop = end[0] if arc else end
        length = np.linalg.norm(stop - start)
        lower, upper = (-ray if i == 0 else 0.0), (length + ray if i == len(ends) - 2 else length)
        pieces.append(line_piece(start, d[i], lower, upper, s))
        s += length
        if arc:
            centre, left, sweep = arc
            angle0 = math.atan2(*(stop - centre)[::-1])
            pieces.append(arc_piece(centre, r, angle0, left, r * sweep, s))
            s += r * sweep
            start = end[1]
        else:
            start = stop
    return pieces


CIRCLE = Circle(centre=[0.55, 0.45], radius=0.08, solid="disc", start_angle=2.5)
HOLE = Circle(centre=[0.55, 0.45], radius=0.12, solid="hole", start_angle=-1.0)
MIXED_POLYLINE = FilletedPolyline(
    points=[[0.5, 0.3], [0.5, 0.45], [0.5, 0.5], [0.6, 0.6], [0.6, 0.8], [0.42, 0.9], [0.3, 0.7]],
    fillet_radius=0.03,
)
INCLINED_LINE = PointNormalLine(point=[0.5, 0.3], normal=[-1.0, 0.5])


def circle_pieces(params):
    side = 1.0 if params.solid == "disc" else -1.0
    length = 2 * math.pi * params.radius
    # Walking with the solid on the right: clockwise round a disc, anticlockwise in a hole.
    return [arc_piece(params.centre, params.radius, params.start_angle, -side, length)]


def line_pieces(point, normal):
    """The line through `point`, s = p·t: at `point`, s is point·t."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    t = np.array([n[1], -n[0]])
    return [line_piece(point, t, -0.5, 0.5, s_start=float(np.dot(point, t)))]


EXACT_SHAPES = {
    "thesis line": (ThesisLine(), line_pieces([0.5, 0.5], [-1.0, 0.0])),
    "inclined line": (INCLINED_LINE, line_pieces([0.5, 0.3], [-1.0, 0.5])),
    "disc": (CIRCLE, circle_pieces(CIRCLE)),
    "hole": (HOLE, circle_pieces(HOLE)),
    "default polyline": (
        FilletedPolyline(),
        filleted_polyline_pieces(FilletedPolyline().points, 0.05, 0.1),
    ),
    "mixed polyline": (
        MIXED_POLYLINE,
        filleted_polyline_pieces(MIXED_POLYLINE.points, 0.03, 0.1),
    ),
    "two-point polyline": (
        FilletedPolyline(points=[[0.5, 0.3], [0.7, 0.6]]),
        [line_piece([0.5, 0.3], [0.2, 0.3], -0.5, 0.5)],  # s from the first point
    ),
}


def wrapped(difference, period):
    return difference if math.isinf(period) else (difference + period / 2) % period - period / 2


@pytest.mark.parametrize("name", EXACT_SHAPES)
def test_exact_shapes_match_the_brute_force_closest_point(name):
    params, pieces = EXACT_SHAPES[name]
    geometry = contour_geometry(params)
    rng = np.random.default_rng(RNG_SEED)
    for p in points_near(pieces, 0.01, 150, rng):
        depth, n, t, kappa, s = reference_frame(pieces, p)
        frame = geometry.frame(float(p[0]), float(p[1]))
        assert frame.penetration == pytest.approx(depth, abs=1e-9)
        assert angle_between(frame.normal, n) < 1e-6
        assert angle_between(frame.tangent, t) < 1e-6
        assert frame.curvature == pytest.approx(kappa, abs=1e-9)
        assert abs(wrapped(frame.s - s, geometry.length)) < 1e-9


@pytest.mark.parametrize("params", [CIRCLE, HOLE], ids=["disc", "hole"])
def test_circle_against_its_closed_forms(params):
    geometry = params.geometry()
    (ox, oy), R, start = params.centre, params.radius, params.start_angle
    disc = params.solid == "disc"
    for turned in np.linspace(0.0, 2 * math.pi, 9)[:-1]:  # angle turned along t from start
        phi = start - turned if disc else start + turned
        for rho in (R - 0.004, R, R + 0.006):
            frame = geometry.frame(ox + rho * math.cos(phi), oy + rho * math.sin(phi))
            radial = (math.cos(phi), math.sin(phi))
            assert frame.penetration == pytest.approx(R - rho if disc else rho - R, abs=1e-15)
            outward = radial if disc else (-radial[0], -radial[1])
            assert frame.normal == pytest.approx(outward, abs=1e-12)
            # t: clockwise round the disc, counter-clockwise round the hole
            along = (radial[1], -radial[0]) if disc else (-radial[1], radial[0])
            assert frame.tangent == pytest.approx(along, abs=1e-12)
            assert frame.curvature == pytest.approx(1 / R if disc else -1 / R, rel=1e-15)
            # s in [−πR, πR): behind the start (where a tool may land) it is negative
            assert -math.pi * R <= frame.s < math.pi * R
            assert abs(wrapped(frame.s - R * turned, 2 * math.pi * R)) < 1e-12
    assert geometry.length == pytest.approx(2 * math.pi * R, rel=1e-15)


def test_default_circle_starts_like_the_thesis_wall():
    frame = Circle().geometry().frame(0.499, 0.5)  # 1 mm left of (0.5, 0.5), outside
    assert frame.penetration == pytest.approx(-0.001, abs=1e-15)
    assert frame.normal == pytest.approx((-1.0, 0.0), abs=1e-15)
    assert frame.tangent == pytest.approx((0.0, 1.0), abs=1e-15)
    assert frame.s == pytest.approx(0.0, abs=1e-15)


def test_thesis_line_frame():
    frame = contour_geometry(ThesisLine()).frame(0.51, 0.8)
    assert frame.penetration == pytest.approx(0.01, abs=1e-15)
    assert frame.normal == (-1.0, 0.0) and frame.tangent == (0.0, 1.0)
    assert frame.curvature == 0.0
    assert frame.s == pytest.approx(0.8, abs=1e-15)  # s = p·t: on the thesis wall, y


# --- Graph walls: first order, within the bounds systems/contour_graph.py documents ---------


def simpson(f, a, b, n=4000):
    """∫_a^b f by Simpson's rule on n (even) intervals."""
    x = np.linspace(a, b, n + 1)
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return (b - a) / n / 3.0 * (w @ f(x))


def graph_pieces(g, g1, g2, origin, angle, lower, upper):
    """The wall u = g(v), world = origin + Rot(angle)·(u, v); s = ∫₀^v √(1 + g′²)."""
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])

    def at(v):
        v = np.atleast_1d(np.asarray(v, float))
        local = np.array([g(v), v]), np.array([g1(v), np.ones_like(v)])
        bend = np.array([g2(v), np.zeros_like(v)])
        return np.asarray(origin, float)[:, None] + rot @ local[0], rot @ local[1], rot @ bend

    def s_of(v):
        return simpson(lambda w: np.sqrt(1.0 + g1(w) ** 2), 0.0, v)

    return [Piece(at, lower, upper, s_of)]


SINE = SineWall(
    amplitude=0.02, wavelength=0.2, phase=0.3, offset=0.01, origin=[0.5, 0.1], angle=0.4
)
POLYNOMIAL = PolynomialWall(coefficients=[0.01, 0.2, 3.0, -5.0], origin=[0.5, 0.4], angle=-0.3)


def sine_reference(w):
    k = 2 * math.pi / w.wavelength
    return (
        lambda v: w.offset + w.amplitude * np.sin(k * v + w.phase),
        lambda v: w.amplitude * k * np.cos(k * v + w.phase),
        lambda v: -w.amplitude * k * k * np.sin(k * v + w.phase),
    )


def polynomial_reference(w):
    g = np.polynomial.Polynomial(w.coefficients)
    return g, g.deriv(), g.deriv(2)


STEEP_SINE = SineWall(amplitude=0.02, wavelength=0.1, angle=-1.2)  # slopes up to 1.26
GRAPH_WALLS = {
    "sine": (SINE, sine_reference(SINE)),
    "steep sine": (STEEP_SINE, sine_reference(STEEP_SINE)),
    "polynomial": (POLYNOMIAL, polynomial_reference(POLYNOMIAL)),
}


def graph_wall_case(name):
    params, (g, g1, g2) = GRAPH_WALLS[name]
    pieces = graph_pieces(g, g1, g2, params.origin, params.angle, -0.3, 0.4)
    G2 = np.max(np.abs(g2(np.linspace(-0.31, 0.41, 100001))))  # max |g″| [1/m]
    return params.geometry(), pieces, G2


@pytest.mark.parametrize("name", GRAPH_WALLS)
def test_graph_wall_stays_within_its_documented_bounds(name):
    geometry, pieces, G2 = graph_wall_case(name)
    rng = np.random.default_rng(RNG_SEED)
    for p in points_near(pieces, 0.001, 150, rng):
        depth, n, t, _, s = reference_frame(pieces, p)
        frame = geometry.frame(float(p[0]), float(p[1]))
        d2 = depth * depth
        assert abs(frame.penetration - depth) <= 0.2 * G2 * d2 + 1e-12
        assert angle_between(frame.normal, n) <= 0.25 * G2**2 * d2 + 1e-10
        assert angle_between(frame.tangent, t) <= 0.25 * G2**2 * d2 + 1e-10
        assert abs(frame.s - s) <= 0.5 * G2 * d2 + 1e-10


@pytest.mark.parametrize("name", GRAPH_WALLS)
def test_graph_wall_is_exact_on_the_wall(name):
    geometry, pieces, _ = graph_wall_case(name)
    for v in np.linspace(-0.25, 0.35, 13):
        c, d1, d2 = (a[:, 0] for a in pieces[0].at(v))
        frame = geometry.frame(float(c[0]), float(c[1]))
        t = d1 / np.linalg.norm(d1)
        assert frame.penetration == pytest.approx(0.0, abs=1e-12)
        assert angle_between(frame.normal, turned_ccw(t)) < 1e-9
        kappa = -(d1[0] * d2[1] - d1[1] * d2[0]) / np.linalg.norm(d1) ** 3
        assert frame.curvature == pytest.approx(kappa, rel=1e-9, abs=1e-9)
        assert frame.s == pytest.approx(pieces[0].s_of(v), abs=1e-9)
        assert geometry.point_at(frame.s) == pytest.approx(tuple(c), abs=1e-9)


def test_default_sine_wall_is_the_thesis_wall_rippled():
    frame = SineWall(amplitude=0.0).geometry().frame(0.51, 0.3)
    assert frame.penetration == pytest.approx(0.01, abs=1e-15)
    assert frame.normal == pytest.approx((-1.0, 0.0), abs=1e-15)
    assert frame.tangent == pytest.approx((0.0, 1.0), abs=1e-15)
    assert frame.s == pytest.approx(0.3, abs=1e-12)  # from the wall's origin (0.5, 0)


# --- One function, three kinds of number ---------------------------------------------------

ALL_SHAPES = {
    **{name: params for name, (params, _) in EXACT_SHAPES.items()},
    **{name: params for name, (params, _) in GRAPH_WALLS.items()},
}


@pytest.mark.parametrize("name", ALL_SHAPES)
def test_floats_arrays_and_expressions_give_the_same_frame(name):
    geometry = contour_geometry(ALL_SHAPES[name])
    rng = np.random.default_rng(RNG_SEED)
    xs, ys = rng.uniform(0.42, 0.68, 40), rng.uniform(0.25, 0.85, 40)
    arrays = geometry.frame(xs, ys)
    x, y = symbolic.Variable("x"), symbolic.Variable("y")
    expressions = geometry.frame(x, y)
    graph = name in GRAPH_WALLS
    assert (expressions.s is None) == graph  # the graph walls' s has no symbolic form

    def flat(frame):
        return [
            frame.penetration,
            *frame.normal,
            *frame.tangent,
            frame.curvature,
            *([] if graph else [frame.s]),
        ]

    for i, (px, py) in enumerate(zip(xs, ys, strict=True)):
        floats = flat(geometry.frame(float(px), float(py)))
        assert all(isinstance(f, float) for f in floats)
        env = {x: px, y: py}
        assert [a[i] for a in flat(arrays)] == pytest.approx(floats, rel=1e-12, abs=1e-12)
        assert [e.Evaluate(env) for e in flat(expressions)] == pytest.approx(
            floats, rel=1e-12, abs=1e-12
        )


# --- s along the polyline; the curve by arc length -----------------------------------------


@pytest.mark.parametrize("name", ["default polyline", "mixed polyline"])
def test_polyline_s_is_continuous_across_features_and_increases_along_t(name):
    params, pieces = EXACT_SHAPES[name]
    geometry = params.geometry()
    step = 1e-4  # m of arc between samples
    previous = previous_point = None
    for piece in pieces:
        for tau in np.arange(piece.lower, piece.upper, step):
            c, d1, _ = (a[:, 0] for a in piece.at(tau))
            frame = geometry.frame(float(c[0]), float(c[1]))
            assert frame.s == pytest.approx(piece.s_of(tau), abs=1e-9)
            if previous is not None:
                assert 0.0 < frame.s - previous.s <= step + 1e-9
                # s grows along t: the chord since the last sample points along t
                chord = c - previous_point
                assert chord @ np.array(frame.tangent) > 0.99 * np.linalg.norm(chord)
            previous, previous_point = frame, c
    assert geometry.length == pytest.approx(pieces[-1].s_of(pieces[-1].upper) - 0.1, abs=1e-12)


@pytest.mark.parametrize("name", ["disc", "hole", "mixed polyline", "inclined line"])
def test_point_at_and_frame_at_follow_the_contour(name):
    params, pieces = EXACT_SHAPES[name]
    geometry = contour_geometry(params)
    length = geometry.length if math.isfinite(geometry.length) else 0.5
    for s in np.linspace(0.0, length, 50, endpoint=False):
        x, y = geometry.point_at(s)
        depth, n, t, kappa, s_ref = reference_frame(pieces, np.array([x, y]))
        assert depth == pytest.approx(0.0, abs=1e-12)
        assert s_ref == pytest.approx(s, abs=1e-9)
        at = geometry.frame_at(s)
        assert at.penetration == 0.0
        assert abs(wrapped(at.s - s, geometry.length)) < 1e-12  # a circle's s: [−πR, πR)
        assert angle_between(at.normal, n) < 1e-9 and angle_between(at.tangent, t) < 1e-9
        assert at.curvature == pytest.approx(kappa, abs=1e-9)
    drawn = geometry.sample(7, 0.0, length)
    assert drawn.shape == (7, 2)
    assert drawn[3] == pytest.approx(geometry.point_at(length / 2), abs=1e-15)


def test_distance_from_the_contour():
    geometry = Circle().geometry()  # the disc of radius 0.1 m round (0.6, 0.5)
    assert geometry.distance(0.45, 0.5) == pytest.approx(0.05, abs=1e-15)
    assert geometry.distance(0.62, 0.5) == pytest.approx(0.08, abs=1e-15)


# --- Validation: each error names its field ------------------------------------------------


@pytest.mark.parametrize(
    ("params", "message"),
    [
        (Circle(radius=0.0), r"^Circle\.radius = 0\.0: must be > 0 m$"),
        (Circle(radius=-0.1), r"^Circle\.radius = -0\.1: must be > 0 m$"),
        (Circle(solid="ring"), r"^Circle\.solid = 'ring': must be one of disc, hole"),
        (Circle(centre=[0.5, math.nan]), r"^Circle\.centre = \[0\.5, nan\]: must be two finite"),
        (Circle(start_angle=math.inf), r"^Circle\.start_angle = inf: must be a finite number$"),
        (FilletedPolyline(points=[[0.5, 0.5]]), r"^FilletedPolyline\.points = .*at least two"),
        (
            FilletedPolyline(points=[[0.5, 0.3], [0.5, 0.5], [0.5, 0.5], [0.6, 0.6]]),
            r"^FilletedPolyline\.points\[2\] = \[0\.5, 0\.5\]: must be different from "
            r"FilletedPolyline\.points\[1\]$",
        ),
        (
            FilletedPolyline(points=[[0.5, 0.3], [0.5, math.inf]]),
            r"^FilletedPolyline\.points\[1\] = \[0\.5, inf\]: must be two finite numbers",
        ),
        (
            FilletedPolyline(points=[[0.5, 0.3], [0.5, 0.5], [0.5, 0.4]]),
            r"^FilletedPolyline\.points\[2\] = \[0\.5, 0\.4\]: must be not back along",
        ),
        (
            FilletedPolyline(fillet_radius=0.0),
            r"^FilletedPolyline\.fillet_radius = 0\.0: must be > 0 m$",
        ),
        (
            # A 90° corner 0.1 m after the start: tangent length r·tan 45° = r ≤ 0.1 m.
            FilletedPolyline(points=[[0.5, 0.3], [0.5, 0.4], [0.8, 0.4]], fillet_radius=0.11),
            r"^FilletedPolyline\.fillet_radius = 0\.11: must be <= 0\.1 m \(the fillets'",
        ),
        (SineWall(wavelength=0.0), r"^SineWall\.wavelength = 0\.0: must be >= 0\.001 m "),
        (SineWall(amplitude=math.nan), r"^SineWall\.amplitude = nan: must be a finite number$"),
        (SineWall(origin=[0.5]), r"^SineWall\.origin = \[0\.5\]: must be two finite numbers"),
        (SineWall(angle=-math.inf), r"^SineWall\.angle = -inf: must be a finite number$"),
        (PolynomialWall(coefficients=[]), r"^PolynomialWall\.coefficients = \[\]: must be at"),
        (
            PolynomialWall(coefficients=[0.0, math.inf]),
            r"^PolynomialWall\.coefficients\[1\] = inf: must be a finite number$",
        ),
    ],
)
def test_bad_parameters_are_refused_with_the_field_named(params, message):
    with pytest.raises(ValueError, match=message):
        params.geometry()


def test_two_fillets_must_fit_in_the_segment_they_share():
    # Two 90° corners 0.1 m apart: each tangent length is r, so r ≤ 0.05 m.
    points = [[0.5, 0.3], [0.5, 0.5], [0.6, 0.5], [0.6, 0.7]]
    assert FilletedPolyline(points=points, fillet_radius=0.05).errors("p") == []
    errors = FilletedPolyline(points=points, fillet_radius=0.051).errors("p")
    assert [e.path for e in errors] == ["p.fillet_radius"]
    assert errors[0].allowed == "<= 0.05"


def test_shapes_load_from_tagged_yaml():
    @dataclass
    class Holder:
        contour: CONTOURS.union(ThesisLine, PointNormalLine) = field(default_factory=ThesisLine)

    text = "contour: !FilletedPolyline {points: [[0.5, 0.3], [0.5, 0.7]], fillet_radius: 0.03}"
    loaded = yaml_load_typed(schema=Holder, data=text).contour
    assert loaded == FilletedPolyline(points=[[0.5, 0.3], [0.5, 0.7]], fillet_radius=0.03)
    for params in (CIRCLE, MIXED_POLYLINE, SINE, POLYNOMIAL):
        assert (
            yaml_load_typed(schema=Holder, data=yaml_dump_typed(Holder(params))).contour == params
        )
