"""Spring-damper wall in the plane of the arm (thesis eq. 3.2.14-3.2.17)."""

from dataclasses import dataclass, field

from pydrake import symbolic
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer, SymbolicVectorSystem

from contour_tracking.systems.contour import (
    CONTOURS,
    ContourGeometry,
    FilletedPolyline,
    LineGeometry,
    SineWall,
    contour_geometry,
)
from contour_tracking.systems.contour_frame import SYMBOLIC
from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
    within,
)
from contour_tracking.systems.planar_arm import ArmLaw, PlanarChain
from contour_tracking.systems.wall_line import PointNormalLine, ThesisLine


@dataclass
class SpringDamper(Checked):
    """The thesis's law (eq. 3.2.15-3.2.17): F_N = k_wall·δ + k_b_wall·max(δ̇, 0)."""

    def errors(self, path: str) -> list[ParameterError]:
        return []  # no fields: k_wall and k_b_wall are the wall's


@dataclass
class HuntCrossley(Checked):
    """F_N = max(k·δⁿ·(1 + α·δ̇), 0) for δ > 0 (Hunt & Crossley 1975, docs/model.md §18.4):
    no force jump at impact (F_N → 0 as δ → 0) and no pull at separation."""

    stiffness: float = 1e7  # k, N/mⁿ; 1e7 with n = 1.5 gives 10 N at δ = 0.1 mm, as the thesis's
    exponent: float = 1.5  # n [–], 1.5 the Hertz contact of a sphere
    damping: float = 2.0  # α, s/m

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *positive(f"{path}.stiffness", self.stiffness, "N/mⁿ"),
            *within(f"{path}.exponent", self.exponent, 1.0, 3.0),
            *non_negative(f"{path}.damping", self.damping, "s/m"),
        ]


@dataclass
class WallParameters(Checked):
    """Table 3.2.3: where the wall is and how stiff; `contour`, when given, a curved
    solid instead of the straight `line` (systems/contour.py, docs/model.md §6)."""

    # The straight wall, in the thesis's form or as a point and normal.
    line: ThesisLine | PointNormalLine = field(default_factory=ThesisLine)
    contour: CONTOURS.union(type(None)) = None  # any registered contour (CONTOURS.bind below)
    k_wall: float = 1e5  # N/m, spring on penetration depth
    k_b_wall: float = 200.0  # N·s/m, damper on penetration velocity
    # Coulomb friction along the tangent, F_t = −μ·F_N·tanh(v_t / v_s) (docs/model.md §5.3);
    # μ = 0, the thesis model, leaves the law as it was.
    friction_coefficient: float = 0.0  # μ [–]
    friction_velocity_scale: float = 1e-3  # v_s [m/s], where tanh replaces sgn
    # The normal law: the thesis's spring-damper (k_wall, k_b_wall) or Hunt–Crossley.
    law: SpringDamper | HuntCrossley = field(default_factory=SpringDamper)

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
            *self.law.errors(f"{path}.law"),
        ]


CONTOURS.bind(WallParameters, "contour", type(None))


def wall_normal_force(
    surface: ContourGeometry, k_wall: float, k_b_wall: float, x, y, vx, vy, law=None
) -> symbolic.Expression:
    """F_N = F_k + F_b [N] (eq. 3.2.15-3.2.17) as a symbolic Expression; zero out of contact.

    The tip position (x, y) [m] and velocity (vx, vy) [m/s] may be symbolic or floats (a
    constant Expression: .Evaluate() gives F_N). δ and the outward normal n come from
    the surface at the tip (docs/model.md §6.1).
    """
    depth, normal = surface_at(surface, x, y)
    return normal_force(k_wall, k_b_wall, depth, normal, (vx, vy), law)


def normal_force(k_wall: float, k_b_wall: float, depth, normal, velocity, law=None):
    """F_N [N] from the penetration δ [m], the outward normal n and the tip velocity
    [m/s], δ̇ = −ṗ·n. `law` None or SpringDamper: eq. 3.2.15-3.2.17, the damper acting
    only while penetrating and moving inward, so the wall never pulls; HuntCrossley:
    max(k·δⁿ·(1 + α·δ̇), 0)."""
    if not isinstance(depth, symbolic.Expression):
        depth = symbolic.Expression(depth)  # floats: a constant, so depth > 0 is a Formula
    depth_rate = -(velocity[0] * normal[0] + velocity[1] * normal[1])
    if isinstance(law, HuntCrossley):
        # δⁿ only where δ > 0 (pow of a negative base is NaN in the branch not taken).
        elastic = law.stiffness * symbolic.pow(symbolic.max(depth, 0.0), law.exponent)
        force = symbolic.max(elastic * (1.0 + law.damping * depth_rate), 0.0)
    else:
        force = k_wall * depth + k_b_wall * symbolic.max(depth_rate, 0.0)  # eq. 3.2.16-3.2.17
    return symbolic.if_then_else(depth > 0.0, force, 0.0)


def contact_friction(mu: float, velocity_scale: float, F_N, v_t):
    """F_t = −μ·F_N·tanh(v_t / v_s) [N] along the tangent (docs/model.md §5.3): Coulomb friction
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
    F_N = normal_force(params.k_wall, params.k_b_wall, depth, normal, velocity, params.law)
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


def _constant(e) -> bool:
    return not isinstance(e, symbolic.Expression) or e.GetVariables().empty()


def frame_stages(contour) -> list[tuple[str, list, list]]:
    """The stages that give a curved contour's (δ, n_x, n_y) at the tip (x, y) [m]:
    (name, input variables, output expressions), the first stage's inputs (x, y), each
    later one's the outputs before it.

    Drake evaluates an Expression as a tree, so a part used several times is computed
    each time; a stage computes it once and passes it on as a variable. Where a stage is
    cut here the variable only stands where its expression stood (Drake merges no sum or
    product across it), so the frame is bit for bit the one-stage surface.frame(x, y).
    A PolynomialWall keeps one stage: its Horner sums of the foot would be merged.
    """
    surface = contour.geometry()
    tip = list(symbolic.MakeVectorContinuousVariable(2, "tip"))
    x, y = (symbolic.Expression(v) for v in tip)
    if isinstance(contour, FilletedPolyline):
        # Each feature's (distance², δ, n) once; the pick of the closest then compares
        # and selects variables, where inline each of δ, n_x, n_y repeated the min chain.
        values, candidates = [], []
        for feature in surface.features:
            row = []
            for e in feature.closest(SYMBOLIC, x, y)[:4]:  # κ and s: not in the law
                if _constant(e):  # a segment's normal
                    row.append(e)
                else:
                    values.append((symbolic.Variable(f"feature_{len(values)}"), e))
                    row.append(symbolic.Expression(values[-1][0]))
            candidates.append(tuple(row))
        _, depth, nx, ny = SYMBOLIC.pick_closest(candidates)
        return [
            ("contour_features", tip, [e for _, e in values]),
            ("contour_frame", [v for v, _ in values], [depth, nx, ny]),
        ]
    if isinstance(contour, SineWall):
        # δ and the foot v_f, then n at the foot, as GraphWallGeometry.frame computes
        # them: inline, n repeated the foot (δ, g, g′) in each of its uses.
        at = list(symbolic.MakeVectorContinuousVariable(2, "foot"))  # δ, v_f
        on = surface.frame_on_wall(SYMBOLIC, *(symbolic.Expression(a) for a in at))
        return [
            ("contour_foot", tip, list(surface.depth_and_foot(SYMBOLIC, x, y))),
            ("contour_frame", at, [on.penetration, *on.normal]),
        ]
    depth, normal = surface_at(surface, x, y)
    return [("contour_frame", tip, [depth, *normal])]


class WallContact(Diagram):
    """Spring-damper wall pushing on the tool tip (thesis eq. 3.2.15-3.2.17).

    .. pydrake_system::
        name: WallContact
        input_ports:
        - arm_state
        output_ports:
        - contact_joint_torque
        - tool_tip_force
        - normal_contact_force

    arm_state is (q1, q2, q̇1, q̇2). tool_tip_force is the wall's force on the tool tip
    in the world frame [N]: F_N along the outward normal, plus contact friction along the
    tangent when μ > 0; contact_joint_torque is J_Mᵀ of it [N·m], the
    generalized force that the plant's applied_generalized_force input takes, i.e. the
    −J_Mᵀ F_e term of eq. 3.1.1 moved to the right-hand side. normal_contact_force is the
    true F_N [N], for the logs and metrics; a controller reads the force sensor instead.

    The law is Drake SymbolicVectorSystems (LeafSystems evaluated in C++) of the
    kinematics and contact_law written symbolically: "torque_law" gives τ = J_Mᵀ F at
    each of the ~22 000 integrator stages of a thesis run, "force_law" gives (F_N, F)
    where they are read (the controller's samples and the log), and a Demultiplexer
    splits that into the two ports. On a straight wall each law is one expression of the
    arm state. On a curved contour "tip_kinematics" (p, ṗ, J_M) and the frame_stages
    (δ, n at p; a polyline's features, then the pick; a sine's foot, then the frame
    there) come first, so each part is evaluated once per stage where Drake's tree walk
    would repeat it for every use. Staging the straight wall's law too would change its
    rounding: Drake sorts the factors of a product by kind (a variable first, an
    if-then-else last) and pulls constants out of products, so F_N as a variable
    reorders 0.28·sin(q1 + q2)·F_N (thesis_ch4's F_N moved by up to 2e-4 N).

    Drake calls every subsystem's time derivatives, and a SymbolicVectorSystem without
    state refuses them, so each law carries one constant state (derivative 0) that
    takes no part in the model; its derivative costs a copy of the law's Environment
    each stage. That, with each subsystem's share of the cache invalidation, makes a
    stage or a system cost about as much as the tree walk it saves: on thesis_ch4
    (callgrind, instructions inside Simulator::AdvanceTo with Python's GC off: 3.30e9
    for 10 s, ~0.48e9 of them the laws' evaluations) the laws in one system cost 8 %
    more, a sin/cos stage 5 % more, F_N staged once per stage (with a Multiplexer) 2 %
    more. Against the previous design (the frame in one stage fed the whole tip vector,
    two MatrixGains split the force) this one runs thesis_ch4 in 0.2 % fewer
    instructions, circle_convex 1 %, sine_wall 4 %, corner_fillet 12 % fewer (wall time
    as a ratio to the bare arm, medians of 9 interleaved rounds: unchanged within noise,
    −2 %, −4 %, −8 %), the logs of all shipped scenarios bit for bit the same. Measured
    earlier: written inline, a curved contour's frame made corner_fillet 3.7 times and
    sine_wall 2.1 times slower; the law as a Python LeafSystem, 0.45 s for thesis_ch4
    against 0.39 s.
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        params: WallParameters | None = None,
        chain: PlanarChain | None = None,
    ):
        super().__init__()
        params = params or WallParameters()
        params.validate()
        surface = params.geometry()
        builder = DiagramBuilder()

        def add_law(name, inputs, outputs):
            return builder.AddNamedSystem(name, law_system(name, inputs, outputs))

        # chain: any planar arm (systems/planar_arm.py); None: the SCARA's l1, l2.
        n = 2 if chain is None else chain.n
        arm_state = symbolic.MakeVectorContinuousVariable(2 * n, "arm_state")
        state = [symbolic.Expression(v) for v in arm_state]
        if chain is None:
            q1, q2, v1, v2 = state
            (x, y), J = tool_tip_position_and_jacobian(q1, q2, l1, l2)
            velocity = tool_tip_velocity(J, v1, v2)
        else:
            (x, y), J = chain.tip_and_jacobian(state[:n])
            velocity = ArmLaw.velocity(J, state[n:])
        if isinstance(surface, LineGeometry):
            # A straight wall: the law is one expression of the arm state.
            law_input, law_source = arm_state, None
            depth, normal = surface_at(surface, x, y)
            tau, force_out = contact_law(params, depth, normal, velocity, J)
        else:
            # A curved contour: the tip's kinematics, then the contour's frame at (x, y)
            # (frame_stages), then the law of (δ, n, ṗ, J_M); a Demultiplexer sends (x, y)
            # to the frame, a Multiplexer joins its (δ, n) to (ṗ, J_M) for the law.
            kinematics = add_law("tip_kinematics", arm_state, [x, y, *velocity, *J[0], *J[1]])
            builder.ExportInput(kinematics.get_input_port(), "arm_state")
            tip = builder.AddNamedSystem("tip_split", Demultiplexer([2, 2 + 2 * n]))  # p | ṗ, J
            builder.Connect(kinematics.get_output_port(), tip.get_input_port())
            frame_output = tip.get_output_port(0)
            for name, inputs, outputs in frame_stages(params.contour):
                stage = add_law(name, inputs, outputs)
                builder.Connect(frame_output, stage.get_input_port())
                frame_output = stage.get_output_port()
            contact = builder.AddNamedSystem("law_input", Multiplexer([3, 2 + 2 * n]))
            builder.Connect(frame_output, contact.get_input_port(0))
            builder.Connect(tip.get_output_port(1), contact.get_input_port(1))
            law_source = contact.get_output_port()
            law_input = symbolic.MakeVectorContinuousVariable(5 + 2 * n, "contact")  # δ, n, ṗ, J
            d, nx, ny, vx, vy, *Js = (symbolic.Expression(v) for v in law_input)
            tau, force_out = contact_law(params, d, (nx, ny), (vx, vy), (Js[:n], Js[n:]))
        # F's zeros as +0.0, as the sums of the MatrixGains that split (F_N, F) before
        # the Demultiplexer gave them (F_N·n_x is −0.0 out of contact where n_x < 0, and
        # a sign of zero reaches atan2 downstream). Evaluated only where F is read.
        F_N, *F = force_out
        F = [f if _constant(f) else symbolic.if_then_else(f == 0.0, 0.0, f) for f in F]
        torque = add_law("torque_law", law_input, list(tau))
        force = add_law("force_law", law_input, [F_N, *F])
        if law_source is None:
            builder.ExportInput(torque.get_input_port(), "arm_state")
            builder.ConnectInput("arm_state", force.get_input_port())
        else:
            builder.Connect(law_source, torque.get_input_port())
            builder.Connect(law_source, force.get_input_port())
        split = builder.AddNamedSystem("force_split", Demultiplexer([1, 2]))  # F_N | F
        builder.Connect(force.get_output_port(), split.get_input_port())
        builder.ExportOutput(torque.get_output_port(), "contact_joint_torque")
        builder.ExportOutput(split.get_output_port(1), "tool_tip_force")
        builder.ExportOutput(split.get_output_port(0), "normal_contact_force")
        builder.BuildInto(self)


def law_system(name: str, inputs, outputs) -> SymbolicVectorSystem:
    """A stateless law `outputs`(inputs) in C++; it carries one constant state, since
    Drake calls every subsystem's time derivatives and a stateless one refuses them."""
    unused = symbolic.Variable(f"{name}_unused")
    return SymbolicVectorSystem(
        state=[unused], dynamics=[symbolic.Expression(0.0)], input=inputs, output=outputs
    )


def sensed_normal_force(
    surface: ContourGeometry,
    l1: float | None = None,
    l2: float | None = None,
    chain: PlanarChain | None = None,
) -> SymbolicVectorSystem:
    """F_s·n [N]: the force sensor's reading F_s projected on the contour's outward
    normal n at the tool tip; input (q1, q2, q̇1, q̇2, F_s,x, F_s,y), output 1. The
    normal component a controller reads: with an ideal sensor it is F_N (F = F_N·n +
    F_t·t, n·t = 0), with a real one it carries the sensor's noise, bias and lag."""
    n = 2 if chain is None else chain.n
    inputs = symbolic.MakeVectorContinuousVariable(2 * n + 2, "state_and_sensor")
    values = [symbolic.Expression(v) for v in inputs]
    Fx, Fy = values[-2:]
    if chain is None:
        x, y = tool_tip_position(values[0], values[1], l1, l2)
    else:
        (x, y), _ = chain.tip_and_jacobian(values[:n])
    _, (nx, ny) = surface_at(surface, x, y)
    return law_system("sensed_normal_force", inputs, [Fx * nx + Fy * ny])
