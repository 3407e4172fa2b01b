"""The thesis's direct-drive SCARA arm as a MultibodyPlant (thesis section 3.1, Table 3.1.1).

The model lives in `urdf/scara_arm.urdf`, which `arm_urdf(ArmParameters())` writes; an
arm with other parameters is parsed from the text `arm_urdf` renders for them, so a
scenario can change any entry of Table 3.1.1 without editing files.
"""

from dataclasses import dataclass

from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.systems.framework import DiagramBuilder

from contour_tracking.systems.joint_friction import AddCoulombFriction, CoulombFrictionParameters
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_most,
    non_negative,
    positive,
    within,
)
from contour_tracking.urdf import SCARA_ARM_URDF


@dataclass
class ArmParameters(Checked):
    """Table 3.1.1 and the motor capacities of section 3.1. Its checks, and why lc1, lc2
    only lie within MAX_LENGTH of their joints: diagrams/validation.py."""

    m1: float = 17.9  # kg, link 1 including the elbow motor
    m2: float = 3.25  # kg, link 2
    I1: float = 0.54  # kg·m², link 1 about its centre of mass, axis z
    I2: float = 0.04  # kg·m², link 2 about its centre of mass, axis z
    J1: float = 0.167  # kg·m², base motor rotor
    J2: float = 0.019  # kg·m², elbow motor rotor
    l1: float = 0.4  # m, joint centre to joint centre
    l2: float = 0.28  # m, elbow joint to tool centre
    lc1: float = 0.277  # m, base joint to link 1 centre of mass
    lc2: float = 0.09  # m, elbow joint to link 2 centre of mass
    B1: float = 3.0  # N·m·s/rad, base viscous friction
    B2: float = 0.6  # N·m·s/rad, elbow viscous friction
    tau1_max: float = 200.0  # N·m, base motor capacity
    tau2_max: float = 40.0  # N·m, elbow motor capacity

    def errors(self, path: str) -> list[ParameterError]:
        link = " (link inertia about its centre of mass)"
        rotor = " (rotor inertia; 0 = no rotor)"
        return [
            *_sized(positive, f"{path}.m1", self.m1, MAX_MASS, "kg"),
            *_sized(positive, f"{path}.m2", self.m2, MAX_MASS, "kg"),
            *_sized(positive, f"{path}.I1", self.I1, MAX_INERTIA, "kg·m²", link),
            *_sized(positive, f"{path}.I2", self.I2, MAX_INERTIA, "kg·m²", link),
            *_sized(non_negative, f"{path}.J1", self.J1, MAX_INERTIA, "kg·m²", rotor),
            *_sized(non_negative, f"{path}.J2", self.J2, MAX_INERTIA, "kg·m²", rotor),
            *_sized(positive, f"{path}.l1", self.l1, MAX_LENGTH, "m"),
            *_sized(positive, f"{path}.l2", self.l2, MAX_LENGTH, "m"),
            *within(f"{path}.lc1", self.lc1, -MAX_LENGTH, MAX_LENGTH, " m" + BEYOND),
            *within(f"{path}.lc2", self.lc2, -MAX_LENGTH, MAX_LENGTH, " m" + BEYOND),
            *non_negative(f"{path}.B1", self.B1, "N·m·s/rad"),
            *non_negative(f"{path}.B2", self.B2, "N·m·s/rad"),
            *positive(f"{path}.tau1_max", self.tau1_max, "N·m"),
            *positive(f"{path}.tau2_max", self.tau2_max, "N·m"),
        ]


# Upper bounds far beyond any table-top arm (the thesis's: 17.9 kg, 0.54 kg·m², 0.4 m),
# inside which the URDF's inertias (I + m·lc²) and the mass matrix stay finite and
# physically valid for Drake; at 1e300 they overflow.
MAX_MASS = 1e4  # kg
MAX_INERTIA = 1e4  # kg·m²
MAX_LENGTH = 10.0  # m, a link's length, or its centre of mass either side of its joint
BEYOND = " (far beyond any table-top arm; larger overflows the URDF's inertias)"


def _sized(lower_check, path, value, upper, unit, note=""):
    """lower_check (positive or non_negative), then at most `upper`."""
    return lower_check(path, value, unit, note) or at_most(path, value, upper, unit, BEYOND)


def link_xml(name, mass, com, izz, length, width, rgba):
    # Ixx = Iyy = Izz is a physically valid inertia; Ixx and Iyy never enter the planar
    # dynamics (both joints turn about z).
    return f"""  <link name="{name}">
    <inertial>
      <origin xyz="{com} 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{izz}" ixy="0" ixz="0" iyy="{izz}" iyz="0" izz="{izz}"/>
    </inertial>
    <visual>
      <origin xyz="{length / 2} 0 0"/>
      <geometry><box size="{length} {width} 0.04"/></geometry>
      <material name="{name}_colour"><color rgba="{rgba}"/></material>
    </visual>
  </link>
"""


def joint_xml(name, parent, child, x, damping, effort):
    return f"""  <joint name="{name}" type="continuous">
    <parent link="{parent}"/>
    <child link="{child}"/>
    <origin xyz="{x} 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="{effort}"/>
    <dynamics damping="{damping}"/>
  </joint>
"""


def transmission_xml(joint, rotor_inertia):
    return f"""  <transmission name="{joint}_transmission">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="{joint}"/>
    <actuator name="{joint}_motor">
      <drake:rotor_inertia value="{rotor_inertia}"/>
      <drake:gear_ratio value="1"/>
    </actuator>
  </transmission>
"""


def arm_urdf(p: ArmParameters) -> str:
    """URDF text of the arm: joints about z, q1 from +x, q2 relative, tool_tip at l2."""
    return (
        '<?xml version="1.0"?>\n'
        "<!-- Generated by systems.scara_arm.arm_urdf from Table 3.1.1 of the thesis. -->\n"
        '<robot name="scara_arm" xmlns:drake="http://drake.mit.edu">\n'
        '  <link name="base"/>\n'
        '  <joint name="base_weld" type="fixed">\n'
        '    <parent link="world"/>\n'
        '    <child link="base"/>\n'
        "  </joint>\n"
        + link_xml("link1", p.m1, p.lc1, p.I1, p.l1, 0.08, "0.3 0.4 0.8 1")
        + link_xml("link2", p.m2, p.lc2, p.I2, p.l2, 0.05, "0.9 0.5 0.2 1")
        + '  <link name="tool_tip"/>\n'
        + joint_xml("shoulder", "base", "link1", 0, p.B1, p.tau1_max)
        + joint_xml("elbow", "link1", "link2", p.l1, p.B2, p.tau2_max)
        + '  <joint name="tool_tip_weld" type="fixed">\n'
        '    <parent link="link2"/>\n'
        '    <child link="tool_tip"/>\n'
        f'    <origin xyz="{p.l2} 0 0"/>\n'
        "  </joint>\n"
        + transmission_xml("shoulder", p.J1)
        + transmission_xml("elbow", p.J2)
        + "</robot>\n"
    )


def AddScaraArm(
    builder: DiagramBuilder,
    *,
    params: ArmParameters | None = None,
    time_step: float = 0.0,
    friction: CoulombFrictionParameters | None = None,
    scene_graph: bool = False,
) -> MultibodyPlant:
    """Adds the arm (named "arm") to `builder`, finalized.

    time_step = 0 gives a continuous-time plant; > 0 a discrete one of that period [s].
    The default parameters load the shipped `urdf/scara_arm.urdf`. `friction` adds the
    joints' Coulomb friction of eq. 3.1.1 (None: viscous B1, B2 only). scene_graph=True
    also adds a SceneGraph holding the links' visual geometry, for a visualizer; the
    simulation does not need it (the wall is a LeafSystem, not geometry), and without
    it a thesis run is ~4 % faster (benchmarks/bench.py).
    """
    if params is not None:
        params.validate()
    if scene_graph:
        plant, _ = AddMultibodyPlantSceneGraph(builder, time_step=time_step)
    else:
        plant = builder.AddSystem(MultibodyPlant(time_step=time_step))
    plant.set_name("arm")
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])  # horizontal arm
    parser = Parser(plant)
    if params is None or params == ArmParameters():
        parser.AddModels(str(SCARA_ARM_URDF))
    else:
        parser.AddModelsFromString(arm_urdf(params), "urdf")
    if friction is not None:
        AddCoulombFriction(plant, friction)
    plant.Finalize()
    return plant
