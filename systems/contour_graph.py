"""A graph wall x = g(y) in its own frame, solid at x > g(y), to first order (docs/model.md §6.4).

The wall's frame has its origin at `origin` and is turned by `angle` [rad] from the
world: a world point is origin + Rot(angle)·(u, v), the wall u = g(v) with the solid at
u > g(v). With angle 0, origin (0.5, 0) and g = 0 this is the thesis wall x = 0.5 m.

For the tip at (u, v), with m = g′(v) and L = √(1 + m²):

- δ = (u − g(v))/L, docs/model.md §6.4's first-order penetration;
- the first-order foot of the perpendicular, v_f = v + δ·m/L, gives n = (−1, g′)/L
  (world: turned by `angle`), t = (n_y, −n_x) (v increasing), κ = g″/L³ and
  s = ∫₀^{v_f} √(1 + g′²) dv, so s = 0 at the wall's origin.

Error bounds against the exact signed distance d (δ at the exact closest point), to
leading order in d, with m and g″ near the foot and G₂ = max |g″| there (from expanding
about the exact foot; tests/test_contour.py checks them with G₂·|d| up to 0.08, and they
held up to G₂·|d| = 0.2, where the next order adds a few per cent):

- penetration: |δ − d| ≈ ½·|g″|·d²·m²/L³ ≤ 0.2·G₂·d²;
- normal and tangent: angle ≈ g″²·d²·|m|·|1 − m²/2|/L⁶ ≤ 0.25·G₂²·d² [rad];
- s: error ≈ |g″|·d²·|m|·|1 − m²/2|/L³ < 0.5·G₂·d² [m].

For the sub-millimetre penetrations here (d = 1 mm on a sine of 2 cm amplitude and 20
cm wavelength, G₂ ≈ 20/m) that is 4 µm, 1e-4 rad and 10 µm. Evaluating n and s at the
tip's own v instead would be first order: off by up to 0.39·G₂·|d| rad and |d·m| m.

Symbolic Expressions give δ, n, t and κ; s, an integral, is None there (the contact
law does not need it). Floats and arrays integrate s by 12-point Gauss–Legendre on
panels of a fixed width from a table of whole panels, built as far as asked for.
"""

import math
from dataclasses import dataclass, field

import numpy as np

from contour_tracking.systems.contour_frame import (
    MATH,
    NUMPY,
    ContourFrame,
    ContourGeometry,
    Ops,
    numbers,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_least,
    finite,
    pair,
    within,
)

_NODES, _WEIGHTS = (a.tolist() for a in np.polynomial.legendre.leggauss(12))


@dataclass(frozen=True)
class _Sine:
    """g(v) = offset + amplitude·sin(2π·v/wavelength + phase)."""

    amplitude: float
    wavenumber: float  # rad/m
    phase: float
    offset: float

    def values(self, ops: Ops, v) -> tuple:
        """(g, g′, g″) at v."""
        a, k = self.amplitude, self.wavenumber
        sin, cos = ops.sin(k * v + self.phase), ops.cos(k * v + self.phase)
        return self.offset + a * sin, a * k * cos, -a * k * k * sin


@dataclass(frozen=True)
class _Polynomial:
    """g(v) = Σ coefficients[i]·v^i."""

    coefficients: tuple[float, ...]

    def values(self, ops: Ops, v) -> tuple:
        g = g1 = g2 = 0.0
        for c in reversed(self.coefficients):  # Horner's rule with two derivatives
            g2 = g2 * v + 2.0 * g1
            g1 = g1 * v + g
            g = g * v + c
        return g, g1, g2


class _ArcLength:
    """s(v) = ∫₀^v √(1 + g′²) dv: whole panels of width h from a table, the rest by GL."""

    def __init__(self, profile, h: float):
        self.profile, self.h = profile, h
        self.table = {0: 0.0}  # panel index k -> s(k·h)

    def _speed(self, ops: Ops, v):
        slope = self.profile.values(ops, v)[1]
        return ops.sqrt(1.0 + slope * slope)

    def _integral(self, ops: Ops, a, b):
        mid, half = (a + b) / 2, (b - a) / 2
        return half * sum(
            w * self._speed(ops, mid + half * z) for z, w in zip(_NODES, _WEIGHTS, strict=True)
        )

    def _knot(self, k: int) -> float:
        step = 1 if k > 0 else -1
        j = k
        while j not in self.table:
            j -= step
        for i in range(j, k, step):  # extend the table from the nearest known knot
            self.table[i + step] = self.table[i] + self._integral(
                MATH, i * self.h, (i + step) * self.h
            )
        return self.table[k]

    def __call__(self, ops: Ops, v):
        if ops is MATH:
            k = math.floor(v / self.h)
            return self._knot(k) + self._integral(MATH, k * self.h, v)
        k = np.floor(v / self.h).astype(int)
        lowest, highest = int(k.min(initial=0)), int(k.max(initial=0))
        knots = np.array([self._knot(i) for i in range(lowest, highest + 1)])
        return knots[k - lowest] + self._integral(NUMPY, k * self.h, v)


class GraphWallGeometry(ContourGeometry):
    """A wall u = g(v) in the frame (origin, angle); see the module's error bounds."""

    def __init__(self, profile, origin: tuple[float, float], angle: float, panel: float):
        self.profile, self.origin, self.angle = profile, origin, angle
        self.cos, self.sin = math.cos(angle), math.sin(angle)
        self.arc_length = _ArcLength(profile, panel)

    def frame(self, x, y) -> ContourFrame:
        ops, x, y = numbers(x, y)
        return self.frame_on_wall(ops, *self.depth_and_foot(ops, x, y))

    def depth_and_foot(self, ops: Ops, x, y):
        """(δ, v_f): the penetration at (x, y) and the wall coordinate v of its foot."""
        c, s = self.cos, self.sin
        dx, dy = x - self.origin[0], y - self.origin[1]
        u, v = c * dx + s * dy, c * dy - s * dx
        g, slope, _ = self.profile.values(ops, v)
        root = ops.sqrt(1.0 + slope * slope)
        depth = (u - g) / root  # docs/model.md §6.4, first order
        return depth, v + depth * slope / root

    def frame_on_wall(self, ops: Ops, depth, v) -> ContourFrame:
        """The frame at the wall point of coordinate v, with penetration `depth`."""
        _, slope, bend = self.profile.values(ops, v)
        root = ops.sqrt(1.0 + slope * slope)
        nu, nv = -1.0 / root, slope / root
        nx, ny = self.cos * nu - self.sin * nv, self.sin * nu + self.cos * nv
        s = None if ops.symbolic else self.arc_length(ops, v)
        return ContourFrame(depth, (nx, ny), (ny, -nx), bend / root**3, s)

    def _v_at(self, s: float) -> float:
        """The v of arc length s, by Newton's method on s(v) (ds/dv = √(1 + g′²) ≥ 1),
        kept to the bracket between 0 and s that holds it (|s(v)| ≥ |v|, s(0) = 0) by
        bisection where a step would leave it: a steep wall's steps overshoot, and s(v)
        far out would integrate panels all the way there."""
        v, (low, high) = s, sorted((0.0, s))
        for _ in range(100):
            slope = self.profile.values(MATH, v)[1]
            error = self.arc_length(MATH, v) - s
            low, high = (low, v) if error > 0.0 else (v, high)
            step = error / math.sqrt(1.0 + slope * slope)
            if not low <= v - step <= high:
                step = v - (low + high) / 2
            v -= step
            if abs(step) < 1e-13:
                return v
        raise ArithmeticError(f"no wall point found at s = {s} m")

    def point_at(self, s: float) -> tuple[float, float]:
        v = self._v_at(s)
        u = self.profile.values(MATH, v)[0]
        return (
            self.origin[0] + self.cos * u - self.sin * v,
            self.origin[1] + self.sin * u + self.cos * v,
        )

    def frame_at(self, s: float) -> ContourFrame:
        return self.frame_on_wall(MATH, 0.0, self._v_at(s))


# m: how far from the arm's base a graph wall's origin (each coordinate) and a sine's
# offset may lie; the arms here reach under 0.8 m. s is integrated on panels from the
# origin (v = 0) to the tip's foot, a table that grows with the distance (at 10³⁰ m it
# never ends): at 2 m and the shortest wavelength, 1 mm, about 4·10⁴ panels.
MAX_ORIGIN = 2.0
FROM_ORIGIN = " (s is integrated on panels from the wall's origin; farther, their table crawls)"


def _frame_errors(wall, path: str) -> list[ParameterError]:
    placed = pair(f"{path}.origin", wall.origin, "(x, y) in m")
    if not placed and max(map(abs, wall.origin)) > MAX_ORIGIN:
        allowed = f"two numbers in [-{MAX_ORIGIN:g}, {MAX_ORIGIN:g}]"
        placed = [ParameterError(f"{path}.origin", wall.origin, allowed, "m", FROM_ORIGIN)]
    return [*placed, *finite(f"{path}.angle", wall.angle)]


# s is integrated on panels of wavelength/16 from the wall's origin: below 1 mm, more
# than 10⁴ panels across the arm's 0.68 m reach, each integrated in Python.
MIN_WAVELENGTH = 1e-3  # m
PANELS = " (s is integrated on wavelength/16 panels; shorter, the table of them crawls)"


@dataclass
class SineWall(Checked):
    """x = offset + amplitude·sin(2π·y/wavelength + phase) in the wall's frame (origin,
    angle [rad]), solid at larger x; the default is the thesis wall x = 0.5 m, rippled."""

    amplitude: float = 0.005  # m, of the sine
    wavelength: float = 0.2  # m, of the sine, along the wall's y
    phase: float = 0.0  # rad, of the sine
    offset: float = 0.0  # m, the sine's mean x in the wall's frame
    origin: list[float] = field(default_factory=lambda: [0.5, 0.0])  # m, the wall frame's origin
    angle: float = 0.0  # rad, the wall frame's turn from the world's

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *finite(f"{path}.amplitude", self.amplitude),
            *at_least(f"{path}.wavelength", self.wavelength, MIN_WAVELENGTH, "m", PANELS),
            *finite(f"{path}.phase", self.phase),
            *within(f"{path}.offset", self.offset, -MAX_ORIGIN, MAX_ORIGIN, " m" + FROM_ORIGIN),
            *_frame_errors(self, path),
        ]

    def curvature_errors(self, path, least: float, note: str, tip, distance) -> list:
        """The least radius of curvature, wavelength²/(4π²·|amplitude|), at least
        `least` [m] (diagrams/validation.py)."""
        shortest = 2.0 * math.pi * math.sqrt(abs(self.amplitude) * least)
        return at_least(f"{path}.wavelength", self.wavelength, shortest, "m", note)

    def geometry(self) -> GraphWallGeometry:
        self.validate()
        k = 2.0 * math.pi / self.wavelength
        profile = _Sine(float(self.amplitude), k, float(self.phase), float(self.offset))
        origin = (float(self.origin[0]), float(self.origin[1]))
        return GraphWallGeometry(profile, origin, float(self.angle), self.wavelength / 16)


@dataclass
class PolynomialWall(Checked):
    """x = Σ coefficients[i]·y^i (ascending powers, [m^(1−i)]) in the wall's frame
    (origin, angle [rad]), solid at larger x; s integrated on 1 cm panels."""

    # [m^(1−i)] coefficients[i] of y^i
    coefficients: list[float] = field(default_factory=lambda: [0.0, 0.0, 1.0])
    origin: list[float] = field(default_factory=lambda: [0.5, 0.5])  # m, the wall frame's origin
    angle: float = 0.0  # rad, the wall frame's turn from the world's

    def errors(self, path: str) -> list[ParameterError]:
        if not self.coefficients:
            return [ParameterError(f"{path}.coefficients", [], "at least one coefficient")]
        return [
            *(
                e
                for i, c in enumerate(self.coefficients)
                for e in finite(f"{path}.coefficients[{i}]", c)
            ),
            *_frame_errors(self, path),
        ]

    def curvature_errors(self, path, least: float, note: str, tip, distance) -> list:
        """The radius of curvature at least `least` [m] along v within `distance` of the
        start's foot (diagrams/validation.py)."""
        surface = self.geometry()
        foot = surface.depth_and_foot(MATH, *tip)[1]
        bend, v = max(
            (abs(surface.frame_on_wall(MATH, 0.0, v).curvature), v)
            for v in foot + distance * np.linspace(-1.0, 1.0, 201)
        )
        if bend * least <= 1.0:
            return []
        allowed = f"a radius of curvature >= {least:.3g} m near the move"
        where = f" (it is {1.0 / bend:.3g} m at v = {v:.4g} m in the wall's frame; {note[2:]}"
        return [ParameterError(f"{path}.coefficients", self.coefficients, allowed, note=where)]

    def geometry(self) -> GraphWallGeometry:
        self.validate()
        profile = _Polynomial(tuple(float(c) for c in self.coefficients))
        origin = (float(self.origin[0]), float(self.origin[1]))
        return GraphWallGeometry(profile, origin, float(self.angle), 0.01)
