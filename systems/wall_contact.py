"""Spring-damper wall in the plane of the arm (thesis eq. 3.2.14-3.2.17)."""

from dataclasses import dataclass, field

from pydrake import symbolic
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, SymbolicVectorSystem

from systems.contour import (
    Circle,
    ContourGeometry,
    FilletedPolyline,
    PolynomialWall,
    SineWall,
    contour_geometry,
)
from systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from systems.parameter_checks import Checked, ParameterError, non_negative, positive
from systems.wall_line import PointNormalLine, ThesisLine


@dataclass
class WallParameters(Checked):
    """Table 3.2.3: where the wall is and how stiff; `contour`, when given, a curved
    solid instead of the straight `line` (systems/contour.py, SPEC §8)."""

    line: ThesisLine | PointNormalLine = field(default_factory=ThesisLine)
    contour: Circle | FilletedPolyline | SineWall | PolynomialWall | None = None
    k_wall: float = 1e5  # N/m, spring on penetration depth
    k_b_wall: float = 200.0  # N·s/m, damper on penetration velocity
    # Coulomb friction along the tangent, F_t = −μ·F_N·tanh(v_t / v_s) (SPEC §8);
    # μ = 0, the thesis model, leaves the law as it was.
    friction_coefficient: float = 0.0  # μ [–]
    friction_velocity_scale: float = 1e-3  # v_s [m/s], where tanh replaces sgn

    def geometry(self) -> ContourGeometry:
        """The wall's surface: the contour if one is given, else the line."""
        return contour_geometry(self.line if self.contour is None else self.contour)

    def errors(self, path: str) -> list[ParameterError]:
        shape = (
            self.line.errors(f"{path}.line")
            if self.contour is None
            else self.contour.errors(f"{path}.contour")
        )
        return [
            *shape,
            *non_negative(f"{path}.k_wall", self.k_wall, "N/m"),
            *non_negative(f"{path}.k_b_wall", self.k_b_wall, "N·s/m"),
            *non_negative(f"{path}.friction_coefficient", self.friction_coefficient),
            *positive(f"{path}.friction_velocity_scale", self.friction_velocity_scale, "m/s"),
        ]


def wall_normal_force(
    surface: ContourGeometry, k_wall: float, k_b_wall: float, x, y, vx, vy
) -> symbolic.Expression:
    """F_N = F_k + F_b [N] (eq. 3.2.15-3.2.17) as a symbolic Expression; zero out of contact.

    The tip position (x, y) [m] and velocity (vx, vy) [m/s] may be symbolic (the wall's
    law below) or floats (a constant Expression: .Evaluate() gives F_N). δ and the
    outward normal n come from the surface at the tip (SPEC §8), δ̇ = −ṗ·n. The damper
    acts only while penetrating and moving inward, so the wall never pulls.
    """
    depth, (nx, ny) = surface_at(surface, x, y)
    if not isinstance(depth, symbolic.Expression):
        depth = symbolic.Expression(depth)  # floats: a constant, so depth > 0 is a Formula
    depth_rate = -(vx * nx + vy * ny)
    force = k_wall * depth + k_b_wall * symbolic.max(depth_rate, 0.0)  # eq. 3.2.16-3.2.17
    return symbolic.if_then_else(depth > 0.0, force, 0.0)


def contact_friction(mu: float, velocity_scale: float, F_N, v_t):
    """F_t = −μ·F_N·tanh(v_t / v_s) [N] along the tangent (SPEC §8): Coulomb friction
    against the sliding, smooth as the joints' is."""
    return -mu * F_N * symbolic.tanh(v_t / velocity_scale)


def surface_at(surface: ContourGeometry, x, y):
    """(δ, n) of the surface at the tip."""
    frame = surface.frame(x, y)
    return frame.penetration, frame.normal


class WallContact(Diagram):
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
    in the world frame [N]: F_N along the outward normal, plus contact friction along the
    tangent when μ > 0; contact_joint_torque is J_Mᵀ of it [N·m], the
    generalized force that the plant's applied_generalized_force input takes, i.e. the
    −J_Mᵀ F_e term of eq. 3.1.1 moved to the right-hand side. normal_force_measured is
    F_N [N], what the force sensor reads.

    The law is Drake SymbolicVectorSystems (LeafSystems evaluated in C++) of the
    kinematics and wall_normal_force written symbolically: "torque_law" gives τ =
    J_Mᵀ n F_N at each of the ~22 000 integrator stages of a thesis run, "force_law" gives
    (F_N, F) where they are read (the controller's samples and the log); F = F_N·n, plus
    the contact friction F_t·t when friction_coefficient > 0.
    Measured on thesis_ch4 (benchmarks/bench.py): 0.45 s for 10 s with the law as a
    Python LeafSystem, 0.40 s as one SymbolicVectorSystem of (τ, F_N), 0.39 s split in
    two. Drake evaluates a SymbolicVectorSystem's derivatives whenever it is
    continuous-time, so each law carries one constant state (derivative 0) that takes no
    part in the model.
    """

    def __init__(self, *, l1: float, l2: float, params: WallParameters | None = None):
        super().__init__()
        params = params or WallParameters()
        params.validate()
        surface = params.geometry()
        arm_state = symbolic.MakeVectorContinuousVariable(4, "arm_state")
        q1, q2, v1, v2 = (symbolic.Expression(v) for v in arm_state)
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, l1, l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        F_N = wall_normal_force(surface, params.k_wall, params.k_b_wall, x, y, vx, vy)
        _, (nx, ny) = surface_at(surface, x, y)
        # The environment's force on the tool: F_N·n, plus friction F_t·t when μ > 0.
        Fx, Fy = F_N * nx, F_N * ny
        if params.friction_coefficient > 0.0:
            tx, ty = ny, -nx  # the tangent: n turned clockwise
            # F_t = slip·F_N (contact_friction with F_N = 1), so F = F_N·(n + slip·t):
            # F_N, a large expression on a curved contour, enters each component once
            # (written out twice, Drake's analysis of the law took ~15 s to build).
            slip = contact_friction(
                params.friction_coefficient,
                params.friction_velocity_scale,
                1.0,
                vx * tx + vy * ty,
            )
            Fx, Fy = F_N * (nx + slip * tx), F_N * (ny + slip * ty)
        tau1, tau2 = jacobian_transpose_times(J, Fx, Fy)
        builder = DiagramBuilder()

        def add_law(name, output):
            unused = symbolic.Variable(f"{name}_unused")
            return builder.AddNamedSystem(
                name,
                SymbolicVectorSystem(
                    state=[unused],
                    dynamics=[symbolic.Expression(0.0)],
                    input=arm_state,
                    output=output,
                ),
            )

        torque = add_law("torque_law", [tau1, tau2])
        force = add_law("force_law", [F_N, Fx, Fy])
        # Selections of the force law's (F_N, F): matrix gains, no state.
        magnitude = builder.AddNamedSystem("normal_force", MatrixGain([[1.0, 0.0, 0.0]]))
        vector = builder.AddNamedSystem(
            "tool_tip_force", MatrixGain([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        )
        builder.Connect(force.get_output_port(), magnitude.get_input_port())
        builder.Connect(force.get_output_port(), vector.get_input_port())
        builder.ExportInput(torque.get_input_port(), "arm_state")
        builder.ConnectInput("arm_state", force.get_input_port())
        builder.ExportOutput(torque.get_output_port(), "contact_joint_torque")
        builder.ExportOutput(vector.get_output_port(), "tool_tip_force")
        builder.ExportOutput(magnitude.get_output_port(), "normal_force_measured")
        builder.BuildInto(self)
