"""Spring-damper wall in the plane of the arm (thesis eq. 3.2.14-3.2.17)."""

import math
from dataclasses import dataclass, field

from pydrake.systems.framework import BasicVector, LeafSystem

from systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)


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
        nx, ny = float(normal[0]), float(normal[1])
        length = math.hypot(nx, ny)
        if not length > 0.0 or not math.isfinite(length):
            raise ValueError(f"wall normal {tuple(normal)} must be finite and non-zero")
        return WallLine(
            point=(float(point[0]), float(point[1])), outward_normal=(nx / length, ny / length)
        )

    @staticmethod
    def from_thesis(a: float, b: float, c: float, d: float, solid_side: int = 1) -> "WallLine":
        """The line a·(y − d) = b·(x − c) of eq. 3.2.14 (a = 0 allowed).

        solid_side = +1 puts the solid where a·(y − d) − b·(x − c) > 0, -1 the other side.
        Table 3.2.3 (a, b, c, d) = (0, −2, 0.5, 0.5) with solid_side = +1 is x = 0.5 m,
        solid at x > 0.5.
        """
        if a == 0.0 and b == 0.0:
            raise ValueError("wall line: a and b must not both be zero")
        if solid_side not in (1, -1):
            raise ValueError(f"wall solid_side must be +1 or -1, got {solid_side}")
        # Gradient of a·(y−d) − b·(x−c) is (−b, a); it points into the solid side +1.
        return WallLine.from_point_normal((c, d), (solid_side * b, -solid_side * a))

    @property
    def tangent(self) -> tuple[float, float]:
        nx, ny = self.outward_normal
        return (ny, -nx)

    def penetration(self, x: float, y: float) -> float:
        """Depth [m] of the point inside the solid; negative when in free space."""
        nx, ny = self.outward_normal
        return (self.point[0] - x) * nx + (self.point[1] - y) * ny


@dataclass
class ThesisLine:
    """The wall line in the thesis's form a·(y − d) = b·(x − c) (eq. 3.2.14, Table 3.2.3).

    solid_side = +1 puts the solid where a·(y − d) − b·(x − c) > 0 (the thesis: x > 0.5).
    """

    a: float = 0.0
    b: float = -2.0
    c: float = 0.5  # m
    d: float = 0.5  # m
    solid_side: int = 1

    def geometry(self) -> WallLine:
        return WallLine.from_thesis(self.a, self.b, self.c, self.d, self.solid_side)


@dataclass
class PointNormalLine:
    """The wall line through `point` with `normal` pointing out of the solid."""

    point: list[float] = field(default_factory=lambda: [0.5, 0.5])  # m
    normal: list[float] = field(default_factory=lambda: [-1.0, 0.0])  # any non-zero length

    def geometry(self) -> WallLine:
        return WallLine.from_point_normal(self.point, self.normal)


@dataclass
class WallParameters:
    """Table 3.2.3: where the wall is and how stiff."""

    line: ThesisLine | PointNormalLine = field(default_factory=ThesisLine)
    k_wall: float = 1e5  # N/m, spring on penetration depth
    k_b_wall: float = 200.0  # N·s/m, damper on penetration velocity


def wall_normal_force(
    line: WallLine, k_wall: float, k_b_wall: float, x: float, y: float, vx: float, vy: float
) -> float:
    """F_N = F_k + F_b [N] (eq. 3.2.15-3.2.17); zero out of contact.

    The damper acts only while penetrating and moving inward, so the wall never pulls.
    """
    depth = line.penetration(x, y)
    if depth <= 0.0:
        return 0.0
    nx, ny = line.outward_normal
    depth_rate = -(vx * nx + vy * ny)
    force = k_wall * depth  # eq. 3.2.16
    if depth_rate > 0.0:
        force += k_b_wall * depth_rate  # eq. 3.2.17
    return force


class WallContact(LeafSystem):
    """Spring-damper wall pushing on the tool tip (thesis eq. 3.2.15-3.2.17).

    .. pydrake_system::
        name: WallContact
        input_ports:
        - arm_state
        output_ports:
        - contact_joint_torque
        - tool_tip_force
        - normal_force_measured

    arm_state is (q1, q2, q̇1, q̇2). tool_tip_force is the wall's force on the tool tip
    (F_N along the outward normal) [N]; contact_joint_torque is J_Mᵀ of it [N·m], the
    generalized force that the plant's applied_generalized_force input takes, i.e. the
    −J_Mᵀ F_e term of eq. 3.1.1 moved to the right-hand side. normal_force_measured is
    F_N [N], what the force sensor reads.
    """

    def __init__(self, *, l1: float, l2: float, params: WallParameters | None = None):
        super().__init__()
        params = params or WallParameters()
        if params.k_wall < 0 or params.k_b_wall < 0:
            raise ValueError(
                f"wall k_wall, k_b_wall must be >= 0, got {params.k_wall}, {params.k_b_wall}"
            )
        self._l1, self._l2 = l1, l2
        self._line = params.line.geometry()
        self._k_wall, self._k_b_wall = params.k_wall, params.k_b_wall
        self._arm_state = self.DeclareVectorInputPort("arm_state", 4)
        self.DeclareVectorOutputPort("contact_joint_torque", 2, self._calc_joint_torque)
        self.DeclareVectorOutputPort("tool_tip_force", 2, self._calc_tip_force)
        self.DeclareVectorOutputPort("normal_force_measured", 1, self._calc_normal_force)

    def _normal_force_and_jacobian(self, context):
        # Runs at every integrator stage (~22 000 times in a thesis run): Python floats
        # (tolist) and one evaluation of the kinematics, ~25 % cheaper than numpy
        # scalars and separate position and Jacobian calls (benchmarks/bench.py).
        q1, q2, v1, v2 = self._arm_state.Eval(context).tolist()
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._l1, self._l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        F_N = wall_normal_force(self._line, self._k_wall, self._k_b_wall, x, y, vx, vy)
        return F_N, J

    def _calc_joint_torque(self, context, output: BasicVector):
        F_N, J = self._normal_force_and_jacobian(context)
        nx, ny = self._line.outward_normal
        output.SetFromVector(jacobian_transpose_times(J, F_N * nx, F_N * ny))

    def _calc_tip_force(self, context, output: BasicVector):
        F_N, _ = self._normal_force_and_jacobian(context)
        nx, ny = self._line.outward_normal
        output.SetFromVector((F_N * nx, F_N * ny))

    def _calc_normal_force(self, context, output: BasicVector):
        F_N, _ = self._normal_force_and_jacobian(context)
        output.SetAtIndex(0, F_N)
