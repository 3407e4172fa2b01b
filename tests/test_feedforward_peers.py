"""The fuzzy tuner's peers (systems/gradient_tuner.py, systems/friction_feedforward.py,
systems/disturbance_observer.py): one sample of each law by hand, the observer's and
the adaptive estimate's convergence against their closed forms, and each in the loop."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    Multiplexer,
    TrajectorySource,
    ZeroOrderHold,
)
from pydrake.trajectories import PiecewisePolynomial

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.analytic_arm import AnalyticScaraArm
from contour_tracking.systems.disturbance_observer import (
    DisturbanceObserver,
    DisturbanceObserverParameters,
)
from contour_tracking.systems.friction_feedforward import (
    AdaptiveFriction,
    AdaptiveFrictionParameters,
    FrictionModelFeedforward,
    FrictionModelParameters,
)
from contour_tracking.systems.gradient_tuner import (
    GradientFeedforwardTuner,
    GradientTunerParameters,
)
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.scara_arm import ArmParameters

T = 0.002
ARM = ArmParameters()


def test_one_gradient_step_by_hand():
    params = GradientTunerParameters(learning_rate=0.5, initial_gains=[1.0, 2.0])
    tuner = GradientFeedforwardTuner(params=params, period=T)
    context = tuner.CreateDefaultContext()
    tuner.GetInputPort("tracking_errors").FixValue(context, [0.002, 1.0, 0.0])  # e_V, e_F, e_s
    tuner.GetInputPort("references").FixValue(context, [10.0, 0.01, 0.0])  # ref_n, ref_t, s_ref
    after = tuner.EvalUniquePeriodicDiscreteUpdate(context).get_vector().get_value()
    # Δk = γ·T·k(0)·e·r/(r² + ε²): k_V with (e_V, ref_t, ε 0.001), k_F with (e_F, ref_n, ε 1).
    assert after[0] == pytest.approx(1.0 + 0.5 * 0.002 * 1.0 * 0.002 * 0.01 / (1e-4 + 1e-6))
    assert after[1] == pytest.approx(2.0 + 0.5 * 0.002 * 2.0 * 1.0 * 10.0 / (100.0 + 1.0))


def test_one_friction_model_sample_by_hand():
    system = FrictionModelFeedforward(
        Fc=(2.0, 0.2),
        B=(3.0, 0.6),
        velocity_scale=1e-3,
        params=FrictionModelParameters(scale=0.5),
        period=T,
    )
    context = system.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(context, [0.3, -1.0, 0.1, -0.0005])
    after = system.EvalUniquePeriodicDiscreteUpdate(context).get_vector().get_value()
    expected = (
        0.5 * (2.0 * math.tanh(0.1 / 1e-3) + 3.0 * 0.1),
        0.5 * (0.2 * math.tanh(-0.0005 / 1e-3) + 0.6 * -0.0005),
    )
    assert after == pytest.approx(expected, rel=1e-12)


def _observed_arm(observer, friction=None, command=None, applied=(0.0, 0.0), until=1.0):
    """The eq. 3.1.1 arm with `observer`'s feedforward torque added to `command` (a
    System with a 2-vector output, zero when None) and a constant applied generalized
    force; returns (times, the observer's states) at every sample."""
    builder = DiagramBuilder()
    arm = builder.AddSystem(AnalyticScaraArm(params=ARM, friction=friction))
    command = builder.AddSystem(command or ConstantVectorSource([0.0, 0.0]))
    total = builder.AddSystem(Adder(2, 2))
    ob = builder.AddSystem(observer)
    builder.Connect(command.get_output_port(0), total.get_input_port(0))
    builder.Connect(ob.GetOutputPort("feedforward_torque"), total.get_input_port(1))
    builder.Connect(total.get_output_port(), arm.GetInputPort("actuation"))
    disturbance = builder.AddSystem(ConstantVectorSource(list(applied)))
    builder.Connect(disturbance.get_output_port(), arm.GetInputPort("applied_generalized_force"))
    builder.Connect(arm.GetOutputPort("state"), ob.GetInputPort("arm_state"))
    builder.Connect(command.get_output_port(0), ob.GetInputPort("joint_torque_command"))
    no_contact = builder.AddSystem(ConstantVectorSource([0.0, 0.0]))
    builder.Connect(no_contact.get_output_port(), ob.GetInputPort("force_measured"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    arm.SetPositions(arm.GetMyMutableContextFromRoot(context), [0.3, -1.2])
    times, states = [], []
    for k in range(int(round(until / T)) + 1):
        simulator.AdvanceTo(k * T + 1e-9)  # just after the update at t_k
        times.append(k * T)
        states.append(ob.GetMyContextFromRoot(context).get_discrete_state_vector().CopyToVector())
    return np.array(times), np.array(states)


def test_the_observer_follows_a_constant_force_with_its_filter():
    # A constant generalized force τ_e: the residual r follows it as the sampled
    # first-order low-pass r(k) = τ_e·(1 − (1 − K_O·T)^k), K_O = 2π·10 Hz; the
    # feedforward −(r − J_Mᵀ·F_s) cancels it, so the arm comes to rest.
    tau_e = np.array([3.0, -1.0])
    observer = DisturbanceObserver(arm=ARM, params=DisturbanceObserverParameters(), period=T)
    times, states = _observed_arm(observer, applied=tau_e, until=0.5)
    K = 2.0 * math.pi * 10.0
    k = np.arange(times.size)
    closed = np.outer(1.0 - (1.0 - K * T) ** k, tau_e)
    assert np.abs(states[:, 2:4] - closed).max() < 0.01 * np.abs(tau_e).max()
    tau_constant = 1.0 / K  # 63 % at one time constant
    at = int(round(tau_constant / T))
    assert states[at, 2:4] / tau_e == pytest.approx(1.0 - math.exp(-1.0), abs=0.03)
    assert states[-1, 0:2] == pytest.approx(-tau_e, rel=1e-3)  # fed forward, cancelled


def test_the_adaptive_estimate_converges_to_a_constant_friction():
    # Both joints driven at constant speed (a sampled PD on a ramp): the Coulomb levels
    # F̂_c converge to the arm's F_c = (2, 0.2) N·m.
    speed = np.array([0.2, -0.3])
    ramp = PiecewisePolynomial.FirstOrderHold(
        [0.0, 10.0],
        np.array([[0.3, -1.2, *speed], [0.3 + 10 * speed[0], -1.2 + 10 * speed[1], *speed]]).T,
    )
    builder = DiagramBuilder()
    reference = builder.AddSystem(TrajectorySource(ramp))
    pd = builder.AddSystem(PidController(kp=[400.0, 100.0], ki=[0.0, 0.0], kd=[40.0, 10.0]))
    hold = builder.AddSystem(ZeroOrderHold(T, 2))
    state = builder.AddSystem(Multiplexer([4]))  # the arm's state, fed back from below
    builder.Connect(reference.get_output_port(), pd.get_input_port_desired_state())
    builder.Connect(state.get_output_port(), pd.get_input_port_estimated_state())
    builder.Connect(pd.get_output_port_control(), hold.get_input_port())
    builder.ExportInput(state.get_input_port(0), "arm_state")
    builder.ExportOutput(hold.get_output_port(), "command")
    command = builder.Build()
    params = AdaptiveFrictionParameters(adaptation_rate=20.0)
    friction = CoulombFrictionParameters()
    observer = AdaptiveFriction(arm=ARM, params=params, period=T)
    times, states = _observed_arm_with_feedback(observer, command, friction, until=1.5)
    assert states[-1, 11:13] == pytest.approx([2.0, 0.2], rel=0.03)


def _observed_arm_with_feedback(observer, command, friction, until):
    builder = DiagramBuilder()
    arm = builder.AddSystem(AnalyticScaraArm(params=ARM, friction=friction))
    control = builder.AddSystem(command)
    total = builder.AddSystem(Adder(2, 2))
    ob = builder.AddSystem(observer)
    builder.Connect(arm.GetOutputPort("state"), control.GetInputPort("arm_state"))
    builder.Connect(control.GetOutputPort("command"), total.get_input_port(0))
    builder.Connect(ob.GetOutputPort("feedforward_torque"), total.get_input_port(1))
    builder.Connect(total.get_output_port(), arm.GetInputPort("actuation"))
    zero = builder.AddSystem(ConstantVectorSource([0.0, 0.0]))
    builder.Connect(zero.get_output_port(), arm.GetInputPort("applied_generalized_force"))
    builder.Connect(zero.get_output_port(), ob.GetInputPort("force_measured"))
    builder.Connect(arm.GetOutputPort("state"), ob.GetInputPort("arm_state"))
    builder.Connect(control.GetOutputPort("command"), ob.GetInputPort("joint_torque_command"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    arm.SetPositions(arm.GetMyMutableContextFromRoot(context), [0.3, -1.2])
    simulator.AdvanceTo(until + 1e-9)
    return None, ob.GetMyContextFromRoot(context).get_discrete_state_vector().CopyToVector()[None]


@pytest.mark.parametrize(
    "feedforward",
    [
        "!GradientTunerParameters {}",
        "!FrictionModelParameters {}",
        "!FrictionModelParameters {scale: 0.5}",
        "!AdaptiveFrictionParameters {}",
        "!DisturbanceObserverParameters {}",
    ],
)
def test_each_peer_runs_in_the_thesis_loop(feedforward):
    scenario = load_scenario("thesis_ch3", [f"feedforward={feedforward}", "duration=3"])
    logs = simulate(scenario).logs
    assert compute_metrics(logs)["status"] == "ok"
    if "tau_ff" in logs:  # what the motors applied: the command plus the feedforward
        limits = [ARM.tau1_max, ARM.tau2_max]
        expected = np.clip(logs["tau_cmd"] + logs["tau_ff"], np.negative(limits), limits)
        assert np.array_equal(logs["tau"], expected)
        assert np.abs(logs["tau_ff"]).max() > 0.1  # it does compensate something


def test_the_repeated_task_goes_back_and_forth():
    from contour_tracking.systems.references import (
        ReferenceParameters,
        pass_windows,
        reference_trajectory,
    )

    params = ReferenceParameters(passes=3, dwell=0.5)
    trajectory = reference_trajectory(params, 0.35)
    # Each pass: 1 s ramp, 4 s cruise, 1 s ramp (5 cm at 1 cm/s); 0.5 s between passes.
    assert pass_windows(params) == [(1.0, 5.0), (7.5, 11.5), (14.0, 18.0)]
    for (start, end), sign in zip(pass_windows(params), (1, -1, 1), strict=True):
        ref_t = trajectory.value((start + end) / 2)[1, 0]
        assert ref_t == pytest.approx(sign * 0.01)
    assert trajectory.value(6.25)[2, 0] == pytest.approx(0.40)  # the dwell at the far end
    assert trajectory.value(12.75)[2, 0] == pytest.approx(0.35)  # back at the start
    assert trajectory.value(25.0)[2, 0] == pytest.approx(0.40)  # after the third pass


def _pass_force_errors(feedforward: str) -> list[float]:
    from contour_tracking.systems.references import pass_windows

    scenario = load_scenario(
        "thesis_ch3", ["references.passes=3", "duration=19", f"feedforward={feedforward}"]
    )
    logs = simulate(scenario).logs
    errors = []
    for start, end in pass_windows(scenario.references):
        window = (logs["t"] >= start) & (logs["t"] < end)
        errors.append(float(np.sqrt(np.mean((logs["F_ref"] - logs["F_N"])[window] ** 2))))
    return errors


def test_iterative_learning_lowers_the_error_from_pass_1_to_pass_3():
    # The thesis line with its joint friction: passes 1 and 3 go the same way, and the
    # learning's pass 3 beats its own pass 1 and the same gains without learning.
    learned = _pass_force_errors("!IterativeLearningParameters {}")
    fixed = _pass_force_errors("!ConstantGains {k_V: 1.0, k_F: 1.0}")
    assert learned[0] == pytest.approx(fixed[0], rel=1e-9)  # nothing learned yet
    assert learned[2] < 0.9 * learned[0]
    assert learned[2] < 0.9 * fixed[2]
