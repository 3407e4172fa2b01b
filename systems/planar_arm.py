"""Any planar serial arm from its URDF: the model, its kinematics, gravity and start pose
(docs/model.md §17).

The class: a chain from the world to the tool frame of revolute joints about the URDF's
z axis and prismatic joints along x-y, with fixed joints between, so the tool moves in
the x-y plane (the arm's plane). `UrdfArm.plane` says where gravity points: horizontal
(the thesis's; gravity along −z has no generalized force on such a chain, so none is
applied), or vertical (gravity −9.81 m/s² along the plane's −y).

`PlanarChain` is the chain read from the plant's joint frames once: a list of fixed
planar offsets and joint motions. Its `tip_and_jacobian(q)` walks it with the sines and
cosines of the cumulative angle, one pair per revolute joint, and takes floats (the
controllers' per-sample path), numpy arrays (whole logs) or pydrake.symbolic
Expressions (the wall's C++ law, systems/wall_contact.py). tests/test_planar_arm.py
holds it to finite differences of the plant's own CalcPointsPositions.
"""

import math
from dataclasses import dataclass, field
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
from pydrake import symbolic
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import PrismaticJoint, RevoluteJoint, WeldJoint

from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    finite,
    non_negative,
    one_of,
    positive,
)
from contour_tracking.systems.scara_arm import joint_xml, link_xml, transmission_xml
from contour_tracking.urdf import SCARA_ARM_URDF

URDF_DIR = SCARA_ARM_URDF.parent

GRAVITY = 9.81  # m/s², along the plane's −y when the plane is vertical
_PLANAR = 1e-9  # tolerance on an axis or a rotation leaving the plane


class ArmModelError(ValueError):
    """A URDF outside the class, or one Drake refuses: one line naming the part, and the
    UrdfArm field it is about (`path`, or `tool_frame` for a missing frame)."""

    def __init__(self, message: str, field: str = "path"):
        super().__init__(message)
        self.field = field


@dataclass
class UrdfArm(Checked):
    """A planar serial arm from a URDF file (docs/model.md §17).

    Its joints' effort limits are the motors' capacities (the controllers saturate at
    them); the URDF's damping is the joints' viscous friction. A redundant arm (more
    joints than the tool's two task directions) gets the null-space term of docs/model.md §17.2."""

    # URDF file; a relative path from the current directory, else a shipped arm's file
    # name in the package's urdf/ folder (planar_3link.urdf).
    path: str = ""  # [–] the URDF file
    tool_frame: str = "tool_tip"  # [–] the frame (a link) whose origin is the tool tip
    plane: str = "horizontal"  # [–] horizontal | vertical (gravity along the plane's −y)
    # rad, a joint-space posture, one per joint (metres for a prismatic joint): the
    # null-space spring's rest pose and the start pose's preference; [] = the start pose.
    posture: list[float] = field(default_factory=list)
    posture_stiffness: float = 0.0  # N·m/rad, the null-space spring K_null
    null_damping: float = 0.0  # N·m·s/rad, the null-space joint damping D_null
    gravity_compensation: bool = True  # [–] vertical plane: τ += g(q), from the plant

    def errors(self, path: str) -> list[ParameterError]:
        errors = [
            *one_of(f"{path}.plane", self.plane, ("horizontal", "vertical")),
            *non_negative(f"{path}.posture_stiffness", self.posture_stiffness, "N·m/rad"),
            *non_negative(f"{path}.null_damping", self.null_damping, "N·m·s/rad"),
        ]
        if errors:
            return errors
        try:
            chain = load_arm(self).chain
        except ArmModelError as error:
            if error.field == "tool_frame":
                allowed = f"a frame of {self.path}"
                return [ParameterError(f"{path}.tool_frame", self.tool_frame, allowed)]
            return [
                ParameterError(
                    f"{path}.path", self.path, "a planar serial arm", note=f" ({error})"
                )
            ]
        if self.posture_stiffness > 0.0 and not self.posture:
            return [ParameterError(f"{path}.posture", [], "the spring's rest pose, one per joint")]
        if self.posture and len(self.posture) != chain.n:
            return [
                ParameterError(
                    f"{path}.posture", self.posture, f"{chain.n} numbers, one per joint, or []"
                )
            ]
        return [ParameterError(f"{path}.posture", self.posture, "finite numbers")] * (
            not all(math.isfinite(v) for v in self.posture)
        )


def _planar(X: RigidTransform, what: str) -> tuple[float, float, float]:
    """(x, y, angle) of a transform that turns about z only, else ArmModelError."""
    R = X.rotation().matrix()
    if abs(R[2, 2] - 1.0) > _PLANAR:
        raise ArmModelError(f"{what} turns out of the x-y plane")
    p = X.translation()
    return float(p[0]), float(p[1]), math.atan2(R[1, 0], R[0, 0])


class PlanarChain:
    """The chain's steps: ("fixed", x, y, angle), ("revolute", sign, index) or
    ("prismatic", a_x, a_y, index), world to tool, in the frames they are expressed in."""

    def __init__(self, steps: list[tuple], n: int, joint_names: list[str]):
        self.steps, self.n, self.joint_names = steps, n, joint_names

    def tip_and_jacobian(self, q) -> tuple[tuple, list[list]]:
        """((x, y), J) with J rows (∂x/∂q, ∂y/∂q), each a list of n entries; q a sequence
        of n floats, numpy arrays or symbolic Expressions."""
        first = q[0]
        if isinstance(first, symbolic.Expression):
            sin, cos = symbolic.sin, symbolic.cos
        elif isinstance(first, np.ndarray):
            sin, cos = np.sin, np.cos
        else:
            sin, cos = math.sin, math.cos
        x = y = 0.0
        angle, c, s = 0.0, 1.0, 0.0  # cumulative angle φ, cos φ, sin φ
        revolute, columns = [], [None] * self.n
        for step in self.steps:
            kind = step[0]
            if kind == "fixed":
                _, dx, dy, da = step
                x, y = x + c * dx - s * dy, y + s * dx + c * dy
                if da:
                    angle = angle + da
                    c, s = cos(angle), sin(angle)
            elif kind == "revolute":
                _, sign, i = step
                revolute.append((i, sign, x, y))
                angle = angle + sign * q[i]
                c, s = cos(angle), sin(angle)
            else:
                _, ax, ay, i = step
                wx, wy = c * ax - s * ay, s * ax + c * ay
                x, y = x + wx * q[i], y + wy * q[i]
                columns[i] = (wx, wy)
        for i, sign, xi, yi in revolute:  # ẑ × (p − p_i), signed by the axis
            columns[i] = (-sign * (y - yi), sign * (x - xi))
        return (x, y), [[col[0] for col in columns], [col[1] for col in columns]]


@dataclass
class ArmModel:
    """A loaded arm: its plant (finalized, gravity by plane), chain and limits."""

    plant: MultibodyPlant
    chain: PlanarChain
    effort_limits: list[float]  # N·m (N for a prismatic joint), joint order
    position_limits: list[tuple[float, float]]  # rad or m

    def gravity_torque(self, context, q) -> np.ndarray:
        """g(q) [N·m]: the torque that holds the arm against gravity, −τ_g of Drake's
        CalcGravityGeneralizedForces (zero in a horizontal plane)."""
        self.plant.SetPositions(context, q)
        return -self.plant.CalcGravityGeneralizedForces(context)


def _number(text: str) -> bool:
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


_MOMENTS = ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")


def _check_inertial(link) -> None:
    """A link's mass > 0 and its inertia physically valid (principal moments >= 0, each
    at most the sum of the other two), else ArmModelError naming the link: Drake only
    warns on either and goes on with a changed or dropped inertia."""
    name, mass = link.get("name"), link.find("inertial/mass")
    value = mass.get("value", "") if mass is not None else "1"
    if not _number(value) or not float(value) > 0.0:
        raise ArmModelError(f"link {name!r}: mass {value} kg, must be > 0 (Drake refuses it)")
    inertia = link.find("inertial/inertia")
    if inertia is None:
        return
    values = [inertia.get(key, "0") for key in _MOMENTS]
    if not all(map(_number, values)):
        raise ArmModelError(f"link {name!r}: inertia {values}, must be finite numbers")
    xx, yy, zz, xy, xz, yz = map(float, values)
    moments = np.linalg.eigvalsh([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    slack = 1e-12 * max(1.0, float(np.max(np.abs(moments))))
    if moments[0] < -slack or moments[2] > moments[0] + moments[1] + slack:
        raise ArmModelError(
            f"link {name!r}: inertia's principal moments {np.round(moments, 6).tolist()} "
            "kg·m², must be >= 0 and each at most the sum of the other two (Drake refuses it)"
        )


def _parse(plant: MultibodyPlant, path: str) -> None:
    file = Path(path)
    if not file.is_file() and (URDF_DIR / path).is_file():  # a shipped arm, by name
        file = URDF_DIR / path
    if not file.is_file():
        raise ArmModelError(
            "no such file, from the current directory or in the package's urdf/ folder"
        )
    try:
        links = ElementTree.parse(file).getroot().iter("link")
    except ElementTree.ParseError as error:
        raise ArmModelError(f"the file does not parse as XML: {error}") from None
    for link in links:
        _check_inertial(link)
    parser = Parser(plant)
    parser.SetStrictParsing()  # Drake's warnings (a model it would change) are refusals
    try:
        parser.AddModels(str(file))
    except Exception as error:  # Drake's parser raises RuntimeError with a long text
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ArmModelError(f"Drake refuses the URDF: {first.replace(str(file), '')}") from None


def load_arm(arm: UrdfArm, plant: MultibodyPlant | None = None) -> ArmModel:
    """Parse arm.path into `plant` (a new continuous one by default), set its gravity by
    the plane, finalize it, and read its chain; ArmModelError if it is outside the class."""
    plant = plant or MultibodyPlant(time_step=0.0)
    _parse(plant, arm.path)
    vertical = arm.plane == "vertical"
    plant.mutable_gravity_field().set_gravity_vector([0.0, -GRAVITY if vertical else 0.0, 0.0])
    try:
        plant.Finalize()
    except Exception as error:
        raise ArmModelError(f"Drake refuses the model: {str(error).splitlines()[0]}") from None
    if not plant.HasFrameNamed(arm.tool_frame):
        raise ArmModelError(f"no frame {arm.tool_frame!r} in {arm.path}", "tool_frame")
    tool = plant.GetFrameByName(arm.tool_frame)
    # The joints from the world to the tool's body, world first.
    path, body = [], tool.body()
    while body.index() != plant.world_body().index():
        joint = next(
            (j for j in map(plant.get_joint, plant.GetJointIndices()) if j.child_body() == body),
            None,
        )
        if joint is None:
            raise ArmModelError(f"link {body.name()!r} is not joined to the world")
        path.append(joint)
        body = joint.parent_body()
    path.reverse()
    moving = [j for j in path if j.num_positions() > 0]
    if len(moving) != plant.num_positions():
        on_chain = {j.index() for j in moving}
        other = next(
            plant.get_joint(i).name()
            for i in plant.GetJointIndices()
            if plant.get_joint(i).num_positions() and i not in on_chain
        )
        raise ArmModelError(f"joint {other!r} does not move the tool (not a serial chain)")
    steps, names = [], []
    for joint in path:
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame()
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
        what = f"joint {joint.name()!r}"
        steps.append(("fixed", *_planar(X_PF, what)))
        if isinstance(joint, WeldJoint):
            steps.append(("fixed", *_planar(joint.X_FM(), what)))
        elif isinstance(joint, RevoluteJoint):
            axis = joint.revolute_axis()
            if abs(abs(axis[2]) - 1.0) > _PLANAR:
                raise ArmModelError(f"{what}: a revolute axis must be ±z, got {axis.tolist()}")
            steps.append(("revolute", 1.0 if axis[2] > 0 else -1.0, joint.position_start()))
        elif isinstance(joint, PrismaticJoint):
            axis = joint.translation_axis()
            if abs(axis[2]) > _PLANAR:
                raise ArmModelError(
                    f"{what}: a prismatic axis must lie in x-y, got {axis.tolist()}"
                )
            steps.append(("prismatic", float(axis[0]), float(axis[1]), joint.position_start()))
        else:
            raise ArmModelError(
                f"{what} is a {joint.type_name()} joint; allowed: revolute, prismatic, fixed"
            )
        steps.append(("fixed", *_planar(X_CM.inverse(), what)))
        names.extend([joint.name()] * joint.num_positions())
    steps.append(
        ("fixed", *_planar(tool.GetFixedPoseInBodyFrame(), f"tool frame {arm.tool_frame!r}"))
    )
    efforts = [math.inf] * plant.num_positions()
    for i in plant.GetJointActuatorIndices():
        actuator = plant.get_joint_actuator(i)
        efforts[actuator.joint().position_start()] = actuator.effort_limit()
    for joint in moving:
        limit = efforts[joint.position_start()]
        if not math.isfinite(limit):
            how = (
                "no actuator (add a <transmission>)"
                if limit == math.inf
                and not any(
                    plant.get_joint_actuator(i).joint().index() == joint.index()
                    for i in plant.GetJointActuatorIndices()
                )
                else "no effort limit (add <limit effort=...>; the motor would be unbounded)"
            )
            raise ArmModelError(f"joint {joint.name()!r} has {how}")
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    return ArmModel(
        plant,
        PlanarChain(steps, plant.num_positions(), names),
        efforts,
        list(zip(lower.tolist(), upper.tolist(), strict=True)),
    )


def chain_inverse_kinematics(
    chain: PlanarChain, tip: tuple[float, float], preference, limits=None
) -> list[float]:
    """Joint positions that put the tool tip at `tip` [m], closest to the joint-space
    `preference` (docs/model.md §17.4): damped least squares from the preference, each
    step Δq = Jᵀ(JJᵀ + λ²I)⁻¹ e plus the null-space pull (I − J⁺J)(q_pref − q), which
    keeps the redundant joints near the preference (the first 100 steps; the last 100
    are pure Newton steps, since the damping lets the pull leak into the task). ValueError
    when the tip is out of reach (the residual stays above 1e-10 m)."""
    q = np.array(preference, dtype=float)
    pref = q.copy()
    for step in range(200):
        (x, y), J = chain.tip_and_jacobian(q.tolist())
        J = np.array(J)
        e = np.array([tip[0] - x, tip[1] - y])
        if np.linalg.norm(e) < 1e-12:
            break
        pinv = J.T @ np.linalg.inv(J @ J.T + 1e-6 * np.eye(2))
        pull = 0.1 * (step < 100)
        q = q + pinv @ e + pull * (np.eye(chain.n) - pinv @ J) @ (pref - q)
        if limits is not None:
            q = np.clip(q, [lo for lo, _ in limits], [hi for _, hi in limits])
    (x, y), _ = chain.tip_and_jacobian(q.tolist())
    miss = math.hypot(tip[0] - x, tip[1] - y)
    if miss > 1e-10:
        raise ValueError(f"tool tip {tuple(tip)} is out of the arm's reach ({miss:.3g} m short)")
    return q.tolist()


@dataclass
class LinkParameters(Checked):
    """One link of a generated planar chain and the joint that drives it (about z)."""

    length: float  # m, joint to next joint (or to the tool tip, for the last link)
    mass: float  # kg
    com: float  # m, joint to the link's centre of mass, along the link
    inertia: float  # kg·m², about the centre of mass, axis z
    rotor: float  # kg·m², motor rotor inertia
    damping: float  # N·m·s/rad, viscous joint friction
    effort: float  # N·m, motor capacity

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *positive(f"{path}.length", self.length, "m"),
            *positive(f"{path}.mass", self.mass, "kg"),
            *finite(f"{path}.com", self.com),
            *positive(f"{path}.inertia", self.inertia, "kg·m²"),
            *non_negative(f"{path}.rotor", self.rotor, "kg·m²"),
            *non_negative(f"{path}.damping", self.damping, "N·m·s/rad"),
            *positive(f"{path}.effort", self.effort, "N·m"),
        ]


# The shipped 3-link arm (urdf/planar_3link.urdf): a direct-drive lab arm of the
# SCARA's class with a wrist link, 0.75 m reach. Masses include the next joint's motor;
# inertias are the links as slender bars (m·l²/12) plus the motor housings; capacities
# are direct-drive motors of that size (a 150 N·m base, as the NSK/Yokogawa DM series).
THREE_LINK = (
    LinkParameters(0.35, 8.0, 0.16, 0.12, 0.05, 1.5, 150.0),
    LinkParameters(0.25, 3.5, 0.11, 0.025, 0.012, 0.5, 50.0),
    LinkParameters(0.15, 1.2, 0.06, 0.003, 0.002, 0.1, 15.0),
)


def planar_chain_urdf(links, name: str = "planar_arm") -> str:
    """URDF text of a serial chain of `links` about z, as the SCARA's (systems/scara_arm.py):
    joint_i at the end of link_{i−1}, q_i relative, the frame tool_tip at the last link's end."""
    for i, link in enumerate(links):
        link.validate(f"links[{i}]")
    colours = ("0.3 0.4 0.8 1", "0.9 0.5 0.2 1", "0.3 0.7 0.4 1", "0.7 0.3 0.6 1")
    body = "".join(
        link_xml(f"link{i + 1}", k.mass, k.com, k.inertia, k.length, 0.06, colours[i % 4])
        for i, k in enumerate(links)
    )
    joints = "".join(
        joint_xml(
            f"joint{i + 1}",
            "base" if i == 0 else f"link{i}",
            f"link{i + 1}",
            0 if i == 0 else links[i - 1].length,
            k.damping,
            k.effort,
        )
        for i, k in enumerate(links)
    )
    transmissions = "".join(
        transmission_xml(f"joint{i + 1}", k.rotor) for i, k in enumerate(links)
    )
    stated = "; ".join(
        f"link{i + 1}: l={k.length} m, m={k.mass} kg, lc={k.com} m, I={k.inertia} kg·m², "
        f"rotor={k.rotor} kg·m², B={k.damping} N·m·s/rad, effort={k.effort} N·m"
        for i, k in enumerate(links)
    )
    return (
        '<?xml version="1.0"?>\n'
        f"<!-- Generated by systems.planar_arm.planar_chain_urdf. {stated} -->\n"
        f'<robot name="{name}" xmlns:drake="http://drake.mit.edu">\n'
        '  <link name="base"/>\n'
        '  <joint name="base_weld" type="fixed">\n'
        '    <parent link="world"/>\n'
        '    <child link="base"/>\n'
        "  </joint>\n"
        + body
        + '  <link name="tool_tip"/>\n'
        + joints
        + '  <joint name="tool_tip_weld" type="fixed">\n'
        f'    <parent link="link{len(links)}"/>\n'
        '    <child link="tool_tip"/>\n'
        f'    <origin xyz="{links[-1].length} 0 0"/>\n'
        "  </joint>\n" + transmissions + "</robot>\n"
    )


class ArmLaw:
    """What a sampled controller does with the arm each sample (docs/model.md §17.2):
    ṗ = J q̇, and τ = Jᵀ F_cmd + Nᵀ τ_0 + g(q) clamped at the effort limits, with
    τ_0 = K_null (q_posture − q) − D_null q̇ and N = I − J⁺J, J⁺ = Jᵀ(JJᵀ)⁻¹ (only on a
    redundant arm, n > 2). g(q) from the controller's own copy of the plant, in a
    vertical plane with gravity_compensation; zero in a horizontal one."""

    def __init__(self, arm: UrdfArm, torque_limits):
        model = load_arm(arm)
        self.chain, self.n = model.chain, model.chain.n
        self._model = model
        self._context = model.plant.CreateDefaultContext()
        limits = model.effort_limits if torque_limits is None else torque_limits
        self._limits = np.array(limits, dtype=float)
        self._gravity = arm.plane == "vertical" and arm.gravity_compensation
        self._redundant = self.n > 2 and (arm.posture_stiffness > 0.0 or arm.null_damping > 0.0)
        self._posture = np.array(arm.posture, dtype=float) if arm.posture else None
        self._K, self._D = arm.posture_stiffness, arm.null_damping

    @staticmethod
    def velocity(J, v) -> tuple[float, float]:
        """ṗ = J q̇ [m/s]."""
        return (
            sum(a * b for a, b in zip(J[0], v, strict=True)),
            sum(a * b for a, b in zip(J[1], v, strict=True)),
        )

    def torque(self, J, q, v, f_x: float, f_y: float) -> list[float]:
        J = np.array(J)
        tau = J.T @ np.array([f_x, f_y])
        if self._redundant:
            q, v = np.array(q), np.array(v)
            pinv = J.T @ np.linalg.inv(J @ J.T)
            N = np.eye(self.n) - pinv @ J
            posture = 0.0 if self._posture is None else self._K * (self._posture - q)
            tau += N.T @ (posture - self._D * v)
        if self._gravity:
            tau += self._model.gravity_torque(self._context, q)
        return np.clip(tau, -self._limits, self._limits).tolist()


def start_pose(arm: UrdfArm, chain: PlanarChain, tip, elbow_sign: int) -> list[float]:
    """The start's joint positions: the IK of `tip` closest to arm.posture, or with no
    posture to every joint after the first bent 1 rad by elbow_sign (docs/model.md §17.4)."""
    preference = arm.posture or [0.0] + [float(elbow_sign)] * (chain.n - 1)
    return chain_inverse_kinematics(chain, tip, preference)


def motor_limits(arm) -> list[float]:
    """The motors' capacities [N·m] per joint: the SCARA's tau1_max, tau2_max, or a URDF
    arm's effort limits."""
    return (
        load_arm(arm).effort_limits if isinstance(arm, UrdfArm) else [arm.tau1_max, arm.tau2_max]
    )
