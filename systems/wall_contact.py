"""Spring-damper wall in the plane of the arm (thesis eq. 3.2.14-3.2.17)."""

from dataclasses import dataclass, field

from pydrake import symbolic
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain, SymbolicVectorSystem

from systems.contour import (
    Circle,
    ContourGeometry,
    FilletedPolyline,
    LineGeometry,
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

    The tip position (x, y) [m] and velocity (vx, vy) [m/s] may be symbolic or floats (a
    constant Expression: .Evaluate() gives F_N). δ and the outward normal n come from
    the surface at the tip (SPEC §8).
    """
    depth, normal = surface_at(surface, x, y)
    return normal_force(k_wall, k_b_wall, depth, normal, (vx, vy))


def normal_force(k_wall: float, k_b_wall: float, depth, normal, velocity):
    """F_N [N] from the penetration δ [m], the outward normal n and the tip velocity
    [m/s] (eq. 3.2.15-3.2.17), δ̇ = −ṗ·n. The damper acts only while penetrating and
    moving inward, so the wall never pulls."""
    if not isinstance(depth, symbolic.Expression):
        depth = symbolic.Expression(depth)  # floats: a constant, so depth > 0 is a Formula
    depth_rate = -(velocity[0] * normal[0] + velocity[1] * normal[1])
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


def contact_law(params: WallParameters, depth, normal, velocity, J):
    """((τ1, τ2), (F_N, Fx, Fy)): the wall's force F on the tool [N] and J_Mᵀ F [N·m].

    F = F_N·n, plus the contact friction F_t·t when μ > 0 (t = n turned clockwise).
    """
    nx, ny = normal
    F_N = normal_force(params.k_wall, params.k_b_wall, depth, normal, velocity)
    Fx, Fy = F_N * nx, F_N * ny
    if params.friction_coefficient > 0.0:
        tx, ty = ny, -nx
        # F_t = slip·F_N (contact_friction with F_N = 1), so F = F_N·(n + slip·t):
        # F_N enters each component once (written out twice, Drake's analysis of a curved
        # contour's law took ~15 s to build).
        slip = contact_friction(
            params.friction_coefficient,
            params.friction_velocity_scale,
            1.0,
            velocity[0] * tx + velocity[1] * ty,
        )
        Fx, Fy = F_N * (nx + slip * tx), F_N * (ny + slip * ty)
    return jacobian_transpose_times(J, Fx, Fy), (F_N, Fx, Fy)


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
    kinematics and contact_law written symbolically: "torque_law" gives τ = J_Mᵀ F at
    each of the ~22 000 integrator stages of a thesis run, "force_law" gives (F_N, F)
    where they are read (the controller's samples and the log). On a straight wall each
    is one expression of the arm state. On a curved contour "tip_kinematics" (p, ṗ,
    J_M) and "contour_frame" (δ, n) come first, so the contour is evaluated once per
    stage: inline, Drake's tree evaluation repeats it for every use of δ and n, and
    corner_fillet ran 3.7 times slower, sine_wall 2.1 times (medians of 3, 10 s runs).
    Staging the straight wall's law too would change its rounding (Drake distributes a
    constant over a sum as it builds an Expression), and the error-controlled steps with
    it: the thesis runs' F_N would move by 3e-5 N RMS.
    Measured on thesis_ch4 (benchmarks/bench.py): 0.45 s for 10 s with the law as a
    Python LeafSystem, 0.40 s as one SymbolicVectorSystem of (τ, F_N), 0.39 s split in
    two. Drake evaluates a SymbolicVectorSystem's derivatives whenever it is
    continuous-time, so each stage carries one constant state (derivative 0) that takes
    no part in the model.
    """

    def __init__(self, *, l1: float, l2: float, params: WallParameters | None = None):
        super().__init__()
        params = params or WallParameters()
        params.validate()
        surface = params.geometry()
        builder = DiagramBuilder()

        def add_law(name, inputs, outputs):
            unused = symbolic.Variable(f"{name}_unused")
            return builder.AddNamedSystem(
                name,
                SymbolicVectorSystem(
                    state=[unused],
                    dynamics=[symbolic.Expression(0.0)],
                    input=inputs,
                    output=outputs,
                ),
            )

        arm_state = symbolic.MakeVectorContinuousVariable(4, "arm_state")
        q1, q2, v1, v2 = (symbolic.Expression(v) for v in arm_state)
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, l1, l2)
        velocity = tool_tip_velocity(J, v1, v2)
        if isinstance(surface, LineGeometry):
            # A straight wall: the law is one expression of the arm state.
            law_input = arm_state
            depth, normal = surface_at(surface, x, y)
            tau, force_out = contact_law(params, depth, normal, velocity, J)
        else:
            # A curved contour: three stages, each output evaluated once per integrator
            # stage. Drake evaluates an Expression as a tree, so written inline the
            # contour's frame would be recomputed for every use of δ and n (~10 times).
            tip = symbolic.MakeVectorContinuousVariable(8, "tip")  # x, y, ṗ, J_M
            kinematics = add_law("tip_kinematics", arm_state, [x, y, *velocity, *J[0], *J[1]])
            tip_x, tip_y, *passed = (symbolic.Expression(v) for v in tip)
            depth, normal = surface_at(surface, tip_x, tip_y)
            frame = add_law("contour_frame", tip, [depth, *normal, *passed])
            builder.Connect(kinematics.get_output_port(), frame.get_input_port())
            law_input = symbolic.MakeVectorContinuousVariable(9, "contact")  # δ, n, ṗ, J_M
            d, nx, ny, vx, vy, J00, J01, J10, J11 = (symbolic.Expression(v) for v in law_input)
            tau, force_out = contact_law(params, d, (nx, ny), (vx, vy), ((J00, J01), (J10, J11)))
        torque = add_law("torque_law", law_input, list(tau))
        force = add_law("force_law", law_input, list(force_out))
        if isinstance(surface, LineGeometry):
            builder.ExportInput(torque.get_input_port(), "arm_state")
            builder.ConnectInput("arm_state", force.get_input_port())
        else:
            builder.ExportInput(kinematics.get_input_port(), "arm_state")
            builder.Connect(frame.get_output_port(), torque.get_input_port())
            builder.Connect(frame.get_output_port(), force.get_input_port())
        # Selections of the force law's (F_N, F): matrix gains, no state.
        magnitude = builder.AddNamedSystem("normal_force", MatrixGain([[1.0, 0.0, 0.0]]))
        vector = builder.AddNamedSystem(
            "tool_tip_force", MatrixGain([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
        )
        builder.Connect(force.get_output_port(), magnitude.get_input_port())
        builder.Connect(force.get_output_port(), vector.get_input_port())
        builder.ExportOutput(torque.get_output_port(), "contact_joint_torque")
        builder.ExportOutput(vector.get_output_port(), "tool_tip_force")
        builder.ExportOutput(magnitude.get_output_port(), "normal_force_measured")
        builder.BuildInto(self)
