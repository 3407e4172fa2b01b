"""The straight wall of the thesis (eq. 3.2.14, Table 3.2.3) and its general form.

A WallLine is a point on the surface and the outward unit normal; ThesisLine and
PointNormalLine are its two parameter forms, the `wall.line` choices of a scenario.
systems/contour.py takes them as the straight contour.
"""

import math
from dataclasses import dataclass, field

from contour_tracking.systems.parameter_checks import Checked, ParameterError, finite, one_of, pair


@dataclass(frozen=True)
class WallLine:
    """A straight wall: a point on its surface and its outward unit normal.

    The outward normal points from the solid into free space. The wall's tangent is the
    outward normal turned 90° clockwise, t = (n_y, -n_x); for the thesis wall x = 0.5 m
    with the solid at x > 0.5, n = (-1, 0) and t = (0, +1), the direction of the move.
    """

    point: tuple[float, float] = (0.5, 0.5)  # m
    outward_normal: tuple[float, float] = (-1.0, 0.0)  # unit vector

    @staticmethod
    def from_point_normal(point, normal) -> "WallLine":
        """Any line, from a point on it and a normal (of any non-zero length) out of the solid."""
        return PointNormalLine(list(point), list(normal)).geometry()

    @staticmethod
    def from_thesis(a: float, b: float, c: float, d: float, solid_side: int = 1) -> "WallLine":
        """The line a·(y − d) = b·(x − c) of eq. 3.2.14 (a = 0 allowed).

        solid_side = +1 puts the solid where a·(y − d) − b·(x − c) > 0, -1 the other side.
        Table 3.2.3 (a, b, c, d) = (0, −2, 0.5, 0.5) with solid_side = +1 is x = 0.5 m,
        solid at x > 0.5.
        """
        return ThesisLine(a, b, c, d, solid_side).geometry()

    @property
    def tangent(self) -> tuple[float, float]:
        nx, ny = self.outward_normal
        return (ny, -nx)

    def penetration(self, x: float, y: float) -> float:
        """Depth [m] of the point inside the solid; negative when in free space."""
        nx, ny = self.outward_normal
        return (self.point[0] - x) * nx + (self.point[1] - y) * ny


@dataclass
class ThesisLine(Checked):
    """The wall line in the thesis's form a·(y − d) = b·(x − c) (eq. 3.2.14, Table 3.2.3).

    solid_side = +1 puts the solid where a·(y − d) − b·(x − c) > 0 (the thesis: x > 0.5).
    """

    a: float = 0.0  # [–] a of a·(y − d) = b·(x − c)
    b: float = -2.0  # [–] b of a·(y − d) = b·(x − c)
    c: float = 0.5  # m, c of a·(y − d) = b·(x − c)
    d: float = 0.5  # m, d of a·(y − d) = b·(x − c)
    solid_side: int = 1  # [–] +1: the solid where a·(y − d) − b·(x − c) > 0, −1 the other side

    def errors(self, path: str) -> list[ParameterError]:
        errors = [e for name in "abcd" for e in finite(f"{path}.{name}", getattr(self, name))]
        if self.a == 0.0 and self.b == 0.0:
            why = " (a·(y − d) = b·(x − c) is a line only if a or b is non-zero)"
            allowed = f"non-zero when {path}.a = {self.a!r}"
            errors.append(ParameterError(f"{path}.b", self.b, allowed, note=why))
        side = " (the side of the line the solid is on)"
        return errors + one_of(f"{path}.solid_side", self.solid_side, (1, -1), side)

    def geometry(self) -> WallLine:
        self.validate()
        # Gradient of a·(y−d) − b·(x−c) is (−b, a); it points into the solid side +1.
        side = self.solid_side
        return PointNormalLine([self.c, self.d], [side * self.b, -side * self.a]).geometry()


@dataclass
class PointNormalLine(Checked):
    """The wall line through `point` with `normal` pointing out of the solid."""

    point: list[float] = field(default_factory=lambda: [0.5, 0.5])  # m, a point (x, y) of the line
    # [–] the outward normal (out of the solid), any non-zero length
    normal: list[float] = field(default_factory=lambda: [-1.0, 0.0])

    def errors(self, path: str) -> list[ParameterError]:
        normal = pair(f"{path}.normal", self.normal, "(n_x, n_y)")
        if not normal and not 0.0 < math.hypot(*self.normal) < math.inf:
            allowed = "a non-zero vector of finite length"
            why = " (pointing out of the solid)"
            normal = [ParameterError(f"{path}.normal", self.normal, allowed, note=why)]
        return pair(f"{path}.point", self.point, "(x, y) in m") + normal

    def geometry(self) -> WallLine:
        self.validate()
        nx, ny = float(self.normal[0]), float(self.normal[1])
        length = math.hypot(nx, ny)
        return WallLine(
            point=(float(self.point[0]), float(self.point[1])),
            outward_normal=(nx / length, ny / length),
        )
