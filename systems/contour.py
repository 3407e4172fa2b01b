"""Contour models: the solid the tool slides on, beyond the thesis's wall (docs/model.md §6).

Each shape's parameters dataclass (Checked, plain fields for the tagged YAML) has
`geometry()`, a ContourGeometry whose `frame(x, y)` gives ContourFrame(penetration δ,
normal n, tangent t, curvature κ, s) for floats, numpy arrays or symbolic Expressions;
systems/contour_frame.py states the conventions (t = n turned clockwise, κ > 0 where the
solid is convex, s increasing along t). The straight wall keeps its two forms from
systems/wall_contact.py (ThesisLine, PointNormalLine): `contour_geometry(params)` takes
those too.

- Line: s = p·t, from the foot of the world origin on the line (on the thesis wall
  x = 0.5 m, s is y, as the thesis's references and figures have it); κ = 0.
- Circle: a solid disc (convex) or a hole in the solid (concave); s from start_angle.
- FilletedPolyline (systems/contour_polyline.py): segments joined by fillet arcs.
- SineWall, PolynomialWall (systems/contour_graph.py): a graph wall x = g(y), first order.
"""

import math
from dataclasses import dataclass, field

from contour_tracking.systems.contour_frame import (
    ContourFrame,
    ContourGeometry,
    like,
    numbers,
    wrap_turns,
)
from contour_tracking.systems.contour_graph import GraphWallGeometry, PolynomialWall, SineWall
from contour_tracking.systems.contour_polyline import FilletedPolyline, PolylineGeometry
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    one_of,
    pair,
    positive,
    within,
)
from contour_tracking.systems.registry import Choice, Registry
from contour_tracking.systems.wall_line import PointNormalLine, ThesisLine, WallLine

__all__ = [
    "Circle",
    "CircleGeometry",
    "CONTOURS",
    "ContourFrame",
    "ContourGeometry",
    "FilletedPolyline",
    "GraphWallGeometry",
    "LineGeometry",
    "as_surface",
    "PolylineGeometry",
    "PolynomialWall",
    "SineWall",
    "contour_geometry",
]


class LineGeometry(ContourGeometry):
    """A straight wall (a WallLine); s = p·t, measured along t."""

    def __init__(self, line: WallLine):
        self.line = line

    def frame(self, x, y) -> ContourFrame:
        _, x, y = numbers(x, y)
        (px, py), (nx, ny), (tx, ty) = self.line.point, self.line.outward_normal, self.line.tangent
        depth = (px - x) * nx + (py - y) * ny
        s = tx * x + ty * y  # the tangential position the thesis's references use
        return ContourFrame(
            depth, (like(nx, depth), like(ny, depth)), (like(tx, s), like(ty, s)), like(0.0, s), s
        )

    def point_at(self, s: float) -> tuple[float, float]:
        (px, py), (tx, ty) = self.line.point, self.line.tangent
        along = s - (px * tx + py * ty)  # from the line's point to where p·t = s
        return (px + along * tx, py + along * ty)

    def frame_at(self, s: float) -> ContourFrame:
        return ContourFrame(0.0, self.line.outward_normal, self.line.tangent, 0.0, s)


class CircleGeometry(ContourGeometry):
    """A circle of the solid's boundary; side +1 a solid disc, −1 a hole in the solid.

    Disc (tool outside): δ = R − |p − o|, n = (p − o)/|p − o|, κ = +1/R, t clockwise.
    Hole (tool inside): δ = |p − o| − R, n = (o − p)/|p − o|, κ = −1/R, t counter-clockwise.
    s = R·(angle turned along t from start_angle), in [−πR, πR): negative behind the start
    (the tool may land there), so s and s_ref − s stay continuous unless the travel goes
    half way round; all undefined at p = o.
    """

    def __init__(self, centre: tuple[float, float], radius: float, side: int, start_angle: float):
        self.centre, self.radius, self.side, self.start_angle = centre, radius, side, start_angle
        self.length = 2.0 * math.pi * radius

    def frame(self, x, y) -> ContourFrame:
        ops, x, y = numbers(x, y)
        R, side = self.radius, self.side
        dx, dy = x - self.centre[0], y - self.centre[1]
        rho = ops.sqrt(dx * dx + dy * dy)
        nx, ny = side * dx / rho, side * dy / rho
        s = R * (
            wrap_turns(ops, side * (self.start_angle - ops.atan2(dy, dx)) + math.pi) - math.pi
        )
        return ContourFrame(side * (R - rho), (nx, ny), (ny, -nx), like(side / R, rho), s)

    def _angle(self, s: float) -> float:
        return self.start_angle - self.side * s / self.radius

    def point_at(self, s: float) -> tuple[float, float]:
        angle = self._angle(s)
        R = self.radius
        return (self.centre[0] + R * math.cos(angle), self.centre[1] + R * math.sin(angle))

    def frame_at(self, s: float) -> ContourFrame:
        angle, side = self._angle(s), self.side
        nx, ny = side * math.cos(angle), side * math.sin(angle)
        half = self.length / 2.0
        return ContourFrame(
            0.0, (nx, ny), (ny, -nx), side / self.radius, (s + half) % self.length - half
        )


TURN = 2.0 * math.pi
# Beyond a turn either way the angle's rounding moves s (at 1e300 by whole turns).
ANGLE_NOTE = " rad (one turn either way; beyond, rounding moves s)"


@dataclass
class Circle(Checked):
    """A circular contour: solid "disc" (the tool presses from outside, convex) or "hole"
    (the solid surrounds it, the tool inside, concave). start_angle [rad] is where s = 0,
    seen from the centre; the defaults start at (0.5, 0.5) with n = (−1, 0), t = (0, 1),
    as the thesis wall does.
    """

    # m, the circle's centre (x, y), world frame
    centre: list[float] = field(default_factory=lambda: [0.6, 0.5])
    radius: float = 0.1  # m, the circle's radius
    solid: str = "disc"  # [–] "disc" (convex, pressed from outside) or "hole" (concave)
    start_angle: float = math.pi  # rad, where s = 0, seen from the centre

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *pair(f"{path}.centre", self.centre, "(x, y) in m"),
            *positive(f"{path}.radius", self.radius, "m"),
            *one_of(f"{path}.solid", self.solid, ("disc", "hole"), " (which side is solid)"),
            *within(f"{path}.start_angle", self.start_angle, -TURN, TURN, ANGLE_NOTE),
        ]

    def curvature_errors(self, path, least: float, note: str, tip, distance) -> list:
        """The radius at least `least` [m] (diagrams/validation.py's curvature check)."""
        return at_least(f"{path}.radius", self.radius, least, "m", note)

    def wrap_errors(self, path, move: list[float]) -> list:
        """s wraps half a turn from start_angle: the move (s along it) starts within a
        quarter turn of it (the tool may land behind its start) and ends an eighth of a
        turn short of the wrap (it may overshoot)."""
        turned = (move[0] / self.radius, move[-1] / self.radius)  # rad from start_angle
        earliest, latest = -math.pi / 2, 7 * math.pi / 8
        if earliest <= turned[0] and turned[1] <= latest:
            return []
        note = (
            f" (s wraps half a turn from it; the move runs {turned[0]:.3g} rad to "
            f"{turned[1]:.3g} rad from it)"
        )
        allowed = f"an angle the move runs {earliest:.3g} rad to {latest:.3g} rad from"
        return [ParameterError(f"{path}.start_angle", self.start_angle, allowed, "", note)]

    def geometry(self) -> CircleGeometry:
        self.validate()
        centre = (float(self.centre[0]), float(self.centre[1]))
        side = 1 if self.solid == "disc" else -1
        return CircleGeometry(centre, float(self.radius), side, float(self.start_angle))


def as_surface(wall) -> ContourGeometry:
    """A ContourGeometry as it is, a WallLine as the straight contour it is."""
    return LineGeometry(wall) if isinstance(wall, WallLine) else wall


# The contour seam's registry (systems/choices.py states the contract): a contour's
# parameters have geometry() and errors(path); the wall's `contour` field takes any.
CONTOURS = Registry("contour", "parameters.geometry() -> ContourGeometry")
CONTOURS.register(Choice("circle", Circle))
CONTOURS.register(Choice("filleted_polyline", FilletedPolyline))
CONTOURS.register(Choice("sine_wall", SineWall))
CONTOURS.register(Choice("polynomial_wall", PolynomialWall))


def contour_geometry(params) -> ContourGeometry:
    """The geometry of any contour's parameters (validated), the two line forms included."""
    if isinstance(params, ThesisLine | PointNormalLine):
        return LineGeometry(params.geometry())
    return params.geometry()
