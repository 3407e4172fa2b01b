"""What every contour model gives at the tool tip, and the arithmetic it is written in.

docs/model.md §6.1: for the tip p = (x, y) and the closest contour point c, ContourFrame holds

- penetration δ = (c − p)·n [m], > 0 inside the solid;
- normal n, the outward unit normal (out of the solid);
- tangent t = n turned clockwise, t = (n_y, −n_x): walking along t the solid is on the
  right (the thesis wall: n = (−1, 0), t = (0, +1));
- curvature κ = dn/ds·t = −dθ_t/ds [1/m]: > 0 where the solid is convex (a disc,
  +1/R), < 0 where it is concave (a hole, −1/R), 0 on a straight stretch; following
  the contour at speed v takes an acceleration v²·κ toward the solid (along −n);
- s [m], the arc length of c from the contour's start, increasing along t.

x and y may be floats (scalar `math`, the controller's 2 ms path), numpy arrays (whole
logs) or pydrake.symbolic Expressions (the wall's law, evaluated by Drake in C++).
"""

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from pydrake import symbolic


class ContourFrame(NamedTuple):
    penetration: Any  # δ [m]
    normal: tuple  # (n_x, n_y)
    tangent: tuple  # (t_x, t_y)
    curvature: Any  # κ [1/m]
    s: Any  # [m]; None where a shape's symbolic form leaves it out


def _pick_floats(candidates):
    best = candidates[0]
    for candidate in candidates[1:]:
        if candidate[0] < best[0]:
            best = candidate
    return best


def _pick_arrays(candidates):
    stacked = [np.stack(np.broadcast_arrays(*column)) for column in zip(*candidates, strict=True)]
    index = np.argmin(stacked[0], axis=0)[np.newaxis]
    return tuple(np.take_along_axis(column, index, axis=0)[0] for column in stacked)


def _pick_expressions(candidates):
    # min() chains evaluate in linear time; nested "closer than the best so far" choices
    # would evaluate the best so far twice per level, exponential in the features.
    nearest = candidates[0][0]
    for candidate in candidates[1:]:
        nearest = symbolic.min(nearest, candidate[0])
    best = candidates[-1]
    for candidate in reversed(candidates[:-1]):
        closest = candidate[0] <= nearest
        best = tuple(
            symbolic.if_then_else(closest, c, b) for c, b in zip(candidate, best, strict=True)
        )
    return best


@dataclass(frozen=True)
class Ops:
    """The functions of one kind of number: floats, numpy arrays or symbolic Expressions."""

    sqrt: Any
    atan2: Any
    sin: Any
    cos: Any
    floor: Any
    minimum: Any
    maximum: Any
    pick_closest: Any  # tuples (distance², ...) -> the tuple of least distance², first on ties
    symbolic: bool = False


MATH = Ops(math.sqrt, math.atan2, math.sin, math.cos, math.floor, min, max, _pick_floats)
NUMPY = Ops(np.sqrt, np.arctan2, np.sin, np.cos, np.floor, np.minimum, np.maximum, _pick_arrays)
SYMBOLIC = Ops(
    symbolic.sqrt,
    symbolic.atan2,
    symbolic.sin,
    symbolic.cos,
    symbolic.floor,
    symbolic.min,
    symbolic.max,
    _pick_expressions,
    symbolic=True,
)


def _expression(value) -> symbolic.Expression:
    return value if isinstance(value, symbolic.Expression) else symbolic.Expression(value)


def numbers(x, y):
    """(ops, x, y): Variables become Expressions, lists and arrays float arrays."""
    if isinstance(x, float | int) and isinstance(y, float | int):
        return MATH, x, y
    symbolic_types = (symbolic.Expression, symbolic.Variable)
    if isinstance(x, symbolic_types) or isinstance(y, symbolic_types):
        return SYMBOLIC, _expression(x), _expression(y)
    return NUMPY, np.asarray(x, dtype=float), np.asarray(y, dtype=float)


def like(value: float, other):
    """The constant `value` as the same kind and shape of number as `other`."""
    return value + 0.0 * other


def wrap_turns(ops: Ops, angle):
    """angle [rad] brought into [0, 2π)."""
    return angle - 2.0 * math.pi * ops.floor(angle / (2.0 * math.pi))


def clamp(ops: Ops, value, lower: float, upper: float):
    """value limited to [lower, upper]; an infinite bound is no bound."""
    if lower > -math.inf:
        value = ops.maximum(value, lower)
    if upper < math.inf:
        value = ops.minimum(value, upper)
    return value


class ContourGeometry:
    """A contour ready for use: frame(x, y), and the curve by arc length for references."""

    length: float = math.inf  # [m] of s's range [0, length]; inf for an unbounded contour

    def frame(self, x, y) -> ContourFrame:
        raise NotImplementedError

    def point_at(self, s: float) -> tuple[float, float]:
        raise NotImplementedError

    def frame_at(self, s: float) -> ContourFrame:
        """The frame at the contour point of arc length s (penetration 0)."""
        raise NotImplementedError

    def sample(self, n: int, s_start: float = 0.0, s_stop: float | None = None) -> np.ndarray:
        """n points (n × 2) [m] evenly spaced in s from s_start to s_stop (default: length)."""
        if s_stop is None:
            if not math.isfinite(self.length):
                raise ValueError(f"{type(self).__name__} is unbounded: give s_stop")
            s_stop = self.length
        return np.array([self.point_at(s) for s in np.linspace(s_start, s_stop, n)])

    def distance(self, x, y):
        """|δ| [m]: how far the point is from the contour (e.g. a start pose's check)."""
        return abs(self.frame(x, y).penetration)
