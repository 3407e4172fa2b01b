"""The 3-link arm in the loop (docs/model.md §17): gravity compensation, the hybrid's
contact with the arm's k_Pv, and the refusal of Coulomb friction on a URDF arm."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.typed_yaml import ScenarioError
from contour_tracking.systems.planar_arm import UrdfArm, load_arm

POSE = [0.3, -0.9, -0.6]


def _drift(compensated: bool) -> float:
    """Largest joint drift [rad] over 1 s of the vertical 3-link arm, no contact, its
    motors holding τ = g(q0) (compensated) or off."""
    arm = UrdfArm(path="planar_3link.urdf", plane="vertical")
    builder = DiagramBuilder()
    model = load_arm(arm)
    plant = builder.AddSystem(model.plant)
    g = model.gravity_torque(model.plant.CreateDefaultContext(), POSE)
    motors = builder.AddSystem(ConstantVectorSource(g if compensated else np.zeros(3)))
    builder.Connect(motors.get_output_port(), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(context, POSE)
    simulator.AdvanceTo(1.0)
    return float(np.max(np.abs(plant.GetPositions(context) - POSE)))


def test_vertical_arm_holds_its_pose_with_gravity_compensation_and_drops_without():
    assert _drift(compensated=True) < 1e-9
    assert _drift(compensated=False) > 0.5


@pytest.mark.parametrize("name", ["planar3_line", "planar3_disc_vertical"])
def test_hybrid_keeps_contact_on_the_3link_arm_at_its_closed_form_force(name):
    # k_Pv = 200 (docs/model.md §17.5); Table 3.2.2's 1000 bounces (16.8 N RMS error).
    scenario = load_scenario(name)
    logs = simulate(scenario, build_diagram(scenario)).logs
    F_N, t = logs["F_N"], logs["t"]
    first = int(np.argmax(F_N > 0.0))
    assert np.all(F_N[t >= t[first] + 0.5] > 0.0)  # on the wall from 0.5 s after contact
    # k_If = 0, no friction: F_N = (k_F + k_Pf)/(1 + k_Pf)·ref_n = 3.5/3·10 N.
    np.testing.assert_allclose(F_N[t >= 8.0], 35.0 / 3.0, atol=0.05)


def test_coulomb_friction_on_a_urdf_arm_is_refused_in_one_line():
    with pytest.raises(ScenarioError, match=r"^friction = .*!NoFriction \{\} with arm !UrdfArm"):
        load_scenario("planar3_line", ["friction=!CoulombFrictionParameters {}"])
