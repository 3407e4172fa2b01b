"""Every subsystem choice of the scenario builds and runs, and the two plants agree."""

import numpy as np
import pytest
from pydrake.multibody.tree import ForceElementIndex
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator

from contour_tracking.diagrams.accuracy import TIGHT_ACCURACY
from contour_tracking.diagrams.build import build_diagram, simulate, start_positions
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario

SHORT = ["duration=1.5"]


@pytest.mark.parametrize(
    ("overrides", "present", "absent"),
    [
        (["feedforward=!NoFeedforward {}"], ["feedforward"], []),
        (["feedforward=!ConstantGains {k_V: 1.0, k_F: 1.0}"], ["feedforward"], []),
        (["plant=!AnalyticPlant {}"], ["arm"], []),
        (["plant=!UrdfPlant {time_step: 0.001}"], ["arm"], ["scene_graph"]),
        (["controller.derivative=!RawDifference {}"], ["controller"], []),
        (["feedforward.chattering=!ForgettingChattering {factor: 0.99}"], ["feedforward"], []),
    ],
)
def test_each_choice_builds_the_named_subsystems(overrides, present, absent):
    base = "thesis_ch4" if any("chattering" in o for o in overrides) else "thesis_ch3"
    diagram = build_diagram(load_scenario(base, overrides)).diagram
    names = {s.get_name() for s in diagram.GetSystems()}
    assert set(present) <= names and not (set(absent) & names)


@pytest.mark.parametrize(("overrides", "hinges"), [([], 2), (["friction=!NoFriction {}"], 0)])
def test_friction_choice_sets_the_plants_coulomb_force_elements(overrides, hinges):
    plant = build_diagram(load_scenario("thesis_ch3", overrides)).diagram.GetSubsystemByName("arm")
    found = [
        plant.get_force_element(ForceElementIndex(i)).__class__.__name__
        for i in range(plant.num_force_elements())
    ]
    assert found.count("DoorHinge") == hinges


@pytest.mark.parametrize(
    "overrides",
    [
        ["feedforward=!NoFeedforward {}"],
        ["friction=!NoFriction {}", "start.tip=[0.47, 0.2]", "start.elbow_sign=1"],
        ["plant=!AnalyticPlant {}"],
        ["plant=!UrdfPlant {time_step: 0.0005}"],
        ["wall.k_wall=3e5", "wall.k_b_wall=400"],
    ],
)
def test_each_choice_runs_and_makes_contact(overrides):
    result = simulate(load_scenario("thesis_ch3", overrides + SHORT))
    assert result.diverged is None
    assert compute_metrics(result.logs)["first_contact_time"] is not None


def test_no_feedforward_means_zero_gains_and_less_push():
    logs = simulate(load_scenario("thesis_ch3", ["feedforward=!NoFeedforward {}"] + SHORT)).logs
    assert np.all(logs["k_V"] == 0.0) and np.all(logs["k_F"] == 0.0)
    # With K_R = 0 the force loop is P only: F = k_Pf·(ref − F) gives F = 2/3·ref, 6.7 N
    # without friction; friction moves it by at most a few newtons, never up to 10 N.
    late = logs["t"] > 1.0
    assert np.mean(logs["F_N"][late]) < 10.0


def test_forgetting_chattering_stays_bounded_where_cumulative_grows():
    cumulative = simulate(load_scenario("thesis_ch4", SHORT)).logs["gamma"]
    forgetting = simulate(
        load_scenario("thesis_ch4", ["feedforward.chattering=!ForgettingChattering {}"] + SHORT)
    ).logs["gamma"]
    # Cumulative Γ never falls (eq. 4.1); with a factor < 1 it decays between jumps and
    # can never exceed the cumulative sum of the same jumps.
    assert np.all(np.diff(cumulative, axis=0) >= 0)
    assert np.all(forgetting <= cumulative + 1e-9)
    assert forgetting[-1, 0] < cumulative[-1, 0]


def test_inclined_wall_is_tracked_along_its_tangent():
    # A wall through (0.5, 0.35) tilted 20° from the y axis, solid beyond it; the tool
    # starts 3 cm off it along the normal.
    n = np.array([-np.cos(np.radians(20)), np.sin(np.radians(20))])
    start = np.array([0.5, 0.35]) + 0.03 * n
    overrides = [
        f"wall.line=!PointNormalLine {{point: [0.5, 0.35], normal: [{n[0]}, {n[1]}]}}",
        f"start.tip=[{start[0]}, {start[1]}]",
        "duration=8",
    ]
    scenario = load_scenario("thesis_ch3", overrides)
    result = simulate(scenario)
    assert result.diverged is None
    logs = result.logs
    t = np.array([n[1], -n[0]])  # the wall's tangent: the normal turned 90° clockwise
    tip = np.column_stack([logs["x"], logs["y"]])
    late = logs["t"] > 2.0
    # The tool stays on the wall (within 1 mm of its line) with a positive force ...
    depth = (np.array([0.5, 0.35]) - tip[late]) @ n
    assert np.all(np.abs(depth) < 1e-3) and np.all(logs["F_N"][late] > 0.0)
    # ... and slides along the tangent: reference minus travelled is the logged error.
    travelled = (tip[-1] - start) @ t
    assert travelled > 0.5 * scenario.references.distance
    assert logs["s_ref"][-1] - (tip[-1] @ t) == pytest.approx(logs["e_s"][-1], abs=1e-12)
    assert logs["s_ref"][-1] - start @ t == pytest.approx(scenario.references.distance)


@pytest.mark.parametrize("name", ["thesis_ch3", "thesis_ch4"])
def test_analytic_plant_gives_the_urdf_plants_trajectories(name):
    # The same equations (eq. 3.1.1) in two forms: they differ only by round-off, which
    # the error-controlled integrator and the stick-slip of the joint friction amplify
    # to the integrator's error. At a tight accuracy that is far inside these bounds.
    tight = [f"simulator.accuracy={TIGHT_ACCURACY}", "duration=6"]
    urdf = simulate(load_scenario(name, tight)).logs
    analytic = simulate(load_scenario(name, ["plant=!AnalyticPlant {}", *tight])).logs
    np.testing.assert_allclose(analytic["y"], urdf["y"], rtol=0, atol=1e-6)  # m
    np.testing.assert_allclose(analytic["x"], urdf["x"], rtol=0, atol=1e-7)  # m
    np.testing.assert_allclose(analytic["F_N"], urdf["F_N"], rtol=0, atol=0.01)  # N
    np.testing.assert_allclose(analytic["k_F"], urdf["k_F"], rtol=0, atol=1e-5)


def test_simulation_reports_the_integrators_work():
    result = simulate(load_scenario("thesis_ch4", ["duration=1.0"]))
    # The 2 ms controller sample ends a step at least every 2 ms, and each third-order
    # Runge-Kutta step evaluates the derivatives three times.
    assert result.steps >= 500
    assert result.derivative_evaluations >= 3 * result.steps


def test_logged_applied_torque_is_the_plants_net_actuation():
    # A 300 N reference from rest commands more than the base motor's 200 N·m: the log's
    # `tau` must be what the MultibodyPlant applies, `tau_cmd` what was asked for.
    scenario = load_scenario("thesis_ch3", ["references.normal_force=300", "duration=0.05"])
    logs = simulate(scenario).logs
    assert abs(logs["tau_cmd"][-1, 0]) > 200.0
    built = build_diagram(scenario)
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    plant = built.diagram.GetSubsystemByName("arm")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, start_positions(scenario))
    # Past the update at t = duration: the controller's state holds the last row's sample.
    simulator.AdvanceTo(scenario.duration + scenario.controller.period / 2)
    applied = plant.get_net_actuation_output_port().Eval(plant_context)
    np.testing.assert_allclose(logs["tau"][-1], applied, rtol=0, atol=1e-9)
    assert abs(applied[0]) == pytest.approx(200.0)
