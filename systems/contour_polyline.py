"""A polyline whose corners are rounded by fillets of one radius (docs/model.md §6.5).

The contour runs from points[0] to points[-1]; the solid is on the right of that
direction of travel (n = t turned counter-clockwise). Each interior corner turning by θ
is replaced by an arc of radius r tangent to both segments, r·tan(|θ|/2) from the
corner: a right turn is a convex corner of the solid (κ = +1/r), a left turn a concave
one (κ = −1/r). The first and last segments go on as rays beyond the end points, where s
is < 0 or > length. The closest feature (segment or arc) wins; the frame is exact and s
continuous wherever the closest point is unique, which holds within r of the contour if
the contour does not come back near itself.
"""

import math
from bisect import bisect_right
from dataclasses import dataclass, field
from itertools import pairwise

from contour_tracking.systems.contour_frame import (
    ContourFrame,
    ContourGeometry,
    Ops,
    clamp,
    like,
    numbers,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    pair,
    positive,
)

_COLLINEAR = 1e-12  # rad: a smaller turn has no arc


@dataclass(frozen=True)
class _Segment:
    start: tuple[float, float]
    tangent: tuple[float, float]
    s_start: float
    lower: float  # [m] along the tangent from start: -inf for the ray before the contour
    upper: float  # the segment's length, or inf for the ray after it

    def closest(self, ops: Ops, x, y) -> tuple:
        """(distance², δ, n_x, n_y, κ, s) of the point nearest (x, y)."""
        (sx, sy), (tx, ty) = self.start, self.tangent
        ax, ay = x - sx, y - sy
        along = clamp(ops, ax * tx + ay * ty, self.lower, self.upper)
        ex, ey = ax - along * tx, ay - along * ty
        depth = ax * ty - ay * tx  # (start − p)·n with n = (−t_y, t_x)
        return (
            ex * ex + ey * ey,
            depth,
            like(-ty, depth),
            like(tx, depth),
            like(0.0, depth),
            self.s_start + along,
        )

    def point_at(self, s: float) -> tuple[float, float]:
        along = s - self.s_start
        return (self.start[0] + along * self.tangent[0], self.start[1] + along * self.tangent[1])

    def frame_at(self, s: float) -> ContourFrame:
        tx, ty = self.tangent
        return ContourFrame(0.0, (-ty, tx), (tx, ty), 0.0, s)


@dataclass(frozen=True)
class _Arc:
    centre: tuple[float, float]
    radius: float
    middle: float  # rad: direction from the centre to the arc's middle (toward the corner)
    half_sweep: float  # rad, > 0
    side: int  # +1: the centre is in the solid (a right turn, convex); −1: a left turn
    s_middle: float

    def closest(self, ops: Ops, x, y) -> tuple:
        (ox, oy), r = self.centre, self.radius
        dx, dy = x - ox, y - oy
        c, s = math.cos(self.middle), math.sin(self.middle)
        turned = clamp(
            ops, ops.atan2(c * dy - s * dx, c * dx + s * dy), -self.half_sweep, self.half_sweep
        )
        ux, uy = ops.cos(self.middle + turned), ops.sin(self.middle + turned)
        ex, ey = dx - r * ux, dy - r * uy  # p − c
        nx, ny = self.side * ux, self.side * uy
        # Travel is clockwise round a convex corner's centre, counter-clockwise otherwise.
        s_arc = self.s_middle - self.side * r * turned
        return (ex * ex + ey * ey, -(ex * nx + ey * ny), nx, ny, like(self.side / r, s_arc), s_arc)

    @property
    def s_start(self) -> float:
        return self.s_middle - self.radius * self.half_sweep

    def point_at(self, s: float) -> tuple[float, float]:
        angle = self.middle - self.side * (s - self.s_middle) / self.radius
        r = self.radius
        return (self.centre[0] + r * math.cos(angle), self.centre[1] + r * math.sin(angle))

    def frame_at(self, s: float) -> ContourFrame:
        angle = self.middle - self.side * (s - self.s_middle) / self.radius
        nx, ny = self.side * math.cos(angle), self.side * math.sin(angle)
        return ContourFrame(0.0, (nx, ny), (ny, -nx), self.side / self.radius, s)


def _unit(a, b) -> tuple[tuple[float, float], float]:
    dx, dy = b[0] - a[0], b[1] - a[1]
    length = math.hypot(dx, dy)
    return (dx / length, dy / length), length


def _turn(d_in, d_out) -> float:
    """Signed angle [rad] from direction d_in to d_out, > 0 counter-clockwise (a left turn)."""
    return math.atan2(
        d_in[0] * d_out[1] - d_in[1] * d_out[0], d_in[0] * d_out[0] + d_in[1] * d_out[1]
    )


def _corners(points) -> tuple[list, list, list]:
    """Unit directions and lengths of the segments, and the turn at each interior point."""
    directions, lengths = zip(*(_unit(a, b) for a, b in pairwise(points)), strict=True)
    turns = [_turn(a, b) for a, b in pairwise(directions)]
    return list(directions), list(lengths), turns


class PolylineGeometry(ContourGeometry):
    """Segments and fillet arcs in the order of travel, s continuous from points[0]."""

    def __init__(self, points: list[tuple[float, float]], fillet_radius: float):
        directions, lengths, turns = _corners(points)
        r = fillet_radius
        # The arc's tangent points lie r·tan(|θ|/2) back and ahead of its corner.
        setback = [0.0] + [r * math.tan(abs(t) / 2) for t in turns] + [0.0]
        self.features, s = [], 0.0
        last = len(lengths) - 1
        for i, (d, length) in enumerate(zip(directions, lengths, strict=True)):
            start = (points[i][0] + setback[i] * d[0], points[i][1] + setback[i] * d[1])
            trimmed = length - setback[i] - setback[i + 1]
            upper = math.inf if i == last else trimmed
            self.features.append(_Segment(start, d, s, -math.inf if i == 0 else 0.0, upper))
            s += trimmed
            if i < last and abs(turns[i]) > _COLLINEAR:
                self.features.append(self._arc(points[i + 1], d, turns[i], r, s))
                s += r * abs(turns[i])
        self.length = s

    @staticmethod
    def _arc(corner, d_in, turn: float, r: float, s_start: float) -> _Arc:
        side = -1 if turn > 0 else 1
        half = abs(turn) / 2
        # The centre lies on the bisector of the corner, r/cos(half) from it.
        bisector = math.atan2(d_in[1], d_in[0]) + turn / 2 + math.copysign(math.pi / 2, turn)
        to_centre = r / math.cos(half)
        centre = (
            corner[0] + to_centre * math.cos(bisector),
            corner[1] + to_centre * math.sin(bisector),
        )
        return _Arc(centre, r, bisector + math.pi, half, side, s_start + r * half)

    def frame(self, x, y) -> ContourFrame:
        ops, x, y = numbers(x, y)
        _, depth, nx, ny, kappa, s = ops.pick_closest(
            [f.closest(ops, x, y) for f in self.features]
        )
        return ContourFrame(depth, (nx, ny), (ny, -nx), kappa, s)

    def _feature_at(self, s: float):
        """The last feature starting at or before s (the first one before the start)."""
        starts = [f.s_start for f in self.features]
        return self.features[max(bisect_right(starts, s) - 1, 0)]

    def point_at(self, s: float) -> tuple[float, float]:
        return self._feature_at(s).point_at(s)

    def frame_at(self, s: float) -> ContourFrame:
        return self._feature_at(s).frame_at(s)


def _cross(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _segments_meet(a, b, c, d) -> bool:
    """Whether the closed segments ab and cd share a point."""
    d1, d2, d3, d4 = _cross(c, d, a), _cross(c, d, b), _cross(a, b, c), _cross(a, b, d)
    if (d1 * d2 < 0.0) and (d3 * d4 < 0.0):
        return True

    def on(p, q, r, turn):  # r on the segment pq, given it is collinear with it
        within_x = min(p[0], q[0]) <= r[0] <= max(p[0], q[0])
        return turn == 0.0 and within_x and min(p[1], q[1]) <= r[1] <= max(p[1], q[1])

    return on(c, d, a, d1) or on(c, d, b, d2) or on(a, b, c, d3) or on(a, b, d, d4)


def _first_crossing(points) -> tuple[int, int] | None:
    """(i, j) of the first segments i < j that meet, not neighbours (which share a point)."""
    for j in range(2, len(points) - 1):
        for i in range(j - 1):
            if _segments_meet(points[i], points[i + 1], points[j], points[j + 1]):
                return i, j
    return None


@dataclass
class FilletedPolyline(Checked):
    """Corner points [m] in the order of travel, solid on the right; every interior corner
    rounded with fillet_radius [m]. The default runs up the thesis wall x = 0.5 (solid at
    x > 0.5) and turns right along y = 0.7 (solid below): a convex corner.
    """

    # m, corner points (x, y) in the order of travel
    points: list[list[float]] = field(default_factory=lambda: [[0.5, 0.3], [0.5, 0.7], [0.8, 0.7]])
    fillet_radius: float = 0.05  # m, the radius of every interior corner's fillet

    def errors(self, path: str) -> list[ParameterError]:
        if len(self.points) < 2:
            return [ParameterError(f"{path}.points", self.points, "at least two points (x, y)")]
        errors = [
            e
            for i, p in enumerate(self.points)
            for e in pair(f"{path}.points[{i}]", p, "(x, y) in m")
        ]
        errors += positive(f"{path}.fillet_radius", self.fillet_radius, "m")
        return errors or self._corner_errors(path)

    def _corner_errors(self, path: str) -> list[ParameterError]:
        points = self.points
        for i, (a, b) in enumerate(pairwise(points)):
            if a[0] == b[0] and a[1] == b[1]:
                return [
                    ParameterError(
                        f"{path}.points[{i + 1}]", b, f"different from {path}.points[{i}]"
                    )
                ]
        directions, lengths, turns = _corners(points)
        for i, turn in enumerate(turns):
            if abs(turn) > math.pi - 1e-9:
                why = " (the contour may not double back on itself)"
                return [
                    ParameterError(
                        f"{path}.points[{i + 2}]",
                        points[i + 2],
                        f"not back along segment {i}",
                        note=why,
                    )
                ]
        crossing = _first_crossing(points)
        if crossing is not None:
            i, j = crossing
            why = " (at a crossing the closest feature jumps, and s with it)"
            return [
                ParameterError(
                    f"{path}.points[{j + 1}]",
                    points[j + 1],
                    f"a segment that does not cross segment {i} (points[{i}] to points[{i + 1}])",
                    note=why,
                )
            ]
        tangents = [0.0] + [math.tan(abs(t) / 2) for t in turns] + [0.0]
        fits = [
            (length / (tangents[i] + tangents[i + 1]), i)
            for i, length in enumerate(lengths)
            if tangents[i] + tangents[i + 1] > 0.0
        ]
        if not fits:
            return []
        largest, i = min(fits)
        if self.fillet_radius <= largest * (1.0 + 1e-12):  # an exact fit, up to rounding
            return []
        why = (
            f" (the fillets' tangent lengths r·tan(θ/2) at points[{i}] and points[{i + 1}]"
            f" must fit in the {lengths[i]:.6g} m segment between them)"
        )
        return [
            ParameterError(
                f"{path}.fillet_radius", self.fillet_radius, f"<= {largest:.6g}", "m", why
            )
        ]

    def curvature_errors(self, path, least: float, note: str, tip, distance) -> list:
        """The fillets' radius at least `least` [m] (diagrams/validation.py)."""
        return at_least(f"{path}.fillet_radius", self.fillet_radius, least, "m", note)

    def geometry(self) -> PolylineGeometry:
        self.validate()
        return PolylineGeometry(
            [(float(x), float(y)) for x, y in self.points], float(self.fillet_radius)
        )
