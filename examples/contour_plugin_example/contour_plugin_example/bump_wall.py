"""A straight wall with a smooth bump toward the tool: in the wall's frame
u = −height / (1 + ((v − centre)/width)²), solid at larger u (a Lorentzian profile, so
the shape is arithmetic only: floats, numpy arrays and Drake's symbolic Expressions
alike, which the wall's C++ law needs). The graph-wall machinery of contour_tracking
(GraphWallGeometry: first-order penetration, normal, arc length) does the rest."""

from dataclasses import dataclass, field

from contour_tracking.systems.contour import CONTOURS
from contour_tracking.systems.contour_graph import GraphWallGeometry
from contour_tracking.systems.parameter_checks import Checked, pair, positive
from contour_tracking.systems.registry import Choice


@dataclass(frozen=True)
class _Lorentzian:
    height: float
    centre: float
    width: float

    def values(self, ops, v) -> tuple:
        """(g, g′, g″) at v: g = −h/(1 + z²), z = (v − c)/w."""
        h, w = self.height, self.width
        z = (v - self.centre) / w
        d = 1.0 + z * z
        return (
            -h / d,
            2.0 * h * z / (w * d * d),
            2.0 * h * (1.0 - 3.0 * z * z) / (w * w * d * d * d),
        )


@dataclass
class BumpWall(Checked):
    """The wall x = origin_x in the world (angle 0) with a bump of `height` toward the
    tool, centred at y = origin_y + centre, `width` its half-width at half height."""

    height: float = 0.01  # m, toward the tool (−x on the thesis wall)
    centre: float = 0.05  # m, along the wall from origin
    width: float = 0.03  # m
    origin: list[float] = field(default_factory=lambda: [0.5, 0.3])  # m

    def errors(self, path: str):
        return [
            *positive(f"{path}.height", self.height, "m"),
            *positive(f"{path}.width", self.width, "m"),
            *pair(f"{path}.origin", self.origin, "(x, y) in m"),
        ]

    def geometry(self) -> GraphWallGeometry:
        self.validate()
        profile = _Lorentzian(float(self.height), float(self.centre), float(self.width))
        origin = (float(self.origin[0]), float(self.origin[1]))
        return GraphWallGeometry(profile, origin, 0.0, self.width / 16)


CONTOURS.register(Choice("bump_wall", BumpWall, description="a wall with a Lorentzian bump"))
