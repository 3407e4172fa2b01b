"""The closed-form arm (thesis eq. 3.1.1-3.1.3) against the MultibodyPlant and numpy."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from contour_tracking.systems.analytic_arm import (
    AnalyticScaraArm,
    coriolis_times_velocity,
    mass_matrix,
)
from contour_tracking.systems.scara_arm import AddScaraArm, ArmParameters

P = ArmParameters()
HEAVIER = ArmParameters(m2=5.0, I2=0.07, J2=0.05, lc2=0.12, B2=1.1, tau2_max=25.0)
RNG = np.random.default_rng(31013)

# Table 3.1.1 and section 3.1, typed in again so these tests do not lean on the dataclass.
m1, m2, I1, I2, J1, J2 = 17.9, 3.25, 0.54, 0.04, 0.167, 0.019  # kg, kg·m²
l1, lc1, lc2 = 0.4, 0.277, 0.09  # m
B1, B2 = 3.0, 0.6  # N·m·s/rad
TAU_MAX = np.array([200.0, 40.0])  # N·m


def M_table(q2):
    """diag(J1, J2) + D(q), eq. 3.1.2 with the numbers of Table 3.1.1."""
    D11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * np.cos(q2)) + I1 + I2
    D12 = m2 * (lc2**2 + l1 * lc2 * np.cos(q2)) + I2
    D22 = m2 * lc2**2 + I2
    return np.diag([J1, J2]) + np.array([[D11, D12], [D12, D22]])


def C_table(q2, v):
    """C(q, q̇) of eq. 3.1.3."""
    return m2 * l1 * lc2 * np.sin(q2) * np.array([[-v[1], -(v[0] + v[1])], [v[0], 0.0]])


def qddot_table(q, v, tau, tau_ext):
    """q̈ from eq. 3.1.1 solved with numpy, the motor torque clamped at its capacity."""
    rhs = np.clip(tau, -TAU_MAX, TAU_MAX) + tau_ext - C_table(q[1], v) @ v - [B1 * v[0], B2 * v[1]]
    return np.linalg.solve(M_table(q[1]), rhs)


def kinetic_energy_table(x):
    """½ q̇ᵀ (diag(J) + D(q)) q̇ [J], rotors included."""
    v = x[2:]
    return 0.5 * v @ M_table(x[1]) @ v


def random_state():
    return np.concatenate([RNG.uniform(-np.pi, np.pi, 2), RNG.uniform(-4.0, 4.0, 2)])


def plant_and_context(params):
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, params=params)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    return plant, plant.GetMyMutableContextFromRoot(root), root


def set_inputs(system, context, tau, tau_ext):
    system.GetInputPort("actuation").FixValue(context, tau)
    system.GetInputPort("applied_generalized_force").FixValue(context, tau_ext)


@pytest.mark.parametrize("params", [P, HEAVIER], ids=["table_3_1_1", "heavier_link2"])
def test_time_derivatives_match_multibody_plant(params):
    plant, plant_context, _ = plant_and_context(params)
    arm = AnalyticScaraArm(params=params)
    arm_context = arm.CreateDefaultContext()
    tau_max = np.array([params.tau1_max, params.tau2_max])
    clamped = 0
    for _ in range(150):
        x = random_state()
        tau = RNG.uniform(-2.0, 2.0, 2) * tau_max  # N·m, half of them beyond the limit
        tau_ext = RNG.uniform(-60.0, 60.0, 2)  # N·m, contact + friction, never clamped
        clamped += int(np.any(np.abs(tau) > tau_max))
        plant.SetPositionsAndVelocities(plant_context, x)
        arm_context.SetContinuousState(x)
        set_inputs(plant, plant_context, tau, tau_ext)
        set_inputs(arm, arm_context, tau, tau_ext)
        expected = plant.EvalTimeDerivatives(plant_context).CopyToVector()
        actual = arm.EvalTimeDerivatives(arm_context).CopyToVector()
        np.testing.assert_array_equal(actual[:2], x[2:])  # q̇ = v
        scale = np.max(np.abs(expected[2:]))
        np.testing.assert_allclose(actual[2:], expected[2:], rtol=1e-10, atol=1e-12 * scale)
    assert clamped > 50  # the effort limits were really exercised


def test_time_derivatives_match_numpy_evaluation_of_eq_3_1_1():
    arm = AnalyticScaraArm(params=ArmParameters())
    context = arm.CreateDefaultContext()
    cases = [
        # (q [rad], q̇ [rad/s], τ [N·m], τ_ext [N·m])
        ([0.0, 0.0], [0.0, 0.0], [10.0, 1.0], [0.0, 0.0]),
        ([0.3, 1.2], [1.5, -2.0], [50.0, -8.0], [3.0, -1.0]),
        ([-2.0, -0.7], [-0.4, 3.1], [250.0, -55.0], [0.0, 0.0]),  # both clamped
        ([1.1, 2.9], [2.2, 0.9], [-900.0, 12.0], [-20.0, 15.0]),  # base clamped
        ([0.0, -math.pi / 2], [0.0, 0.0], [0.0, 0.0], [0.0, 5.0]),  # τ_ext alone
    ]
    for q, v, tau, tau_ext in cases:
        context.SetContinuousState([*q, *v])
        set_inputs(arm, context, tau, tau_ext)
        xdot = arm.EvalTimeDerivatives(context).CopyToVector()
        np.testing.assert_array_equal(xdot[:2], v)
        np.testing.assert_allclose(xdot[2:], qddot_table(q, v, tau, tau_ext), rtol=1e-12)


def test_clamping_is_per_joint_at_the_motor_capacities():
    arm = AnalyticScaraArm(params=ArmParameters())
    context = arm.CreateDefaultContext()
    context.SetContinuousState([0.2, 0.9, 0.0, 0.0])

    def qddot(tau, tau_ext=(0.0, 0.0)):
        set_inputs(arm, context, tau, tau_ext)
        return arm.EvalTimeDerivatives(context).CopyToVector()[2:]

    np.testing.assert_array_equal(qddot([200.0, -40.0]), qddot([1e6, -1e6]))
    np.testing.assert_array_equal(qddot([-200.0, 3.0]), qddot([-201.0, 3.0]))
    # τ_ext is not clamped: 300 N·m through it moves the arm more than 200 N·m of motor.
    assert abs(qddot([0.0, 0.0], [300.0, 0.0])[0]) > abs(qddot([300.0, 0.0])[0])


def test_mass_matrix_and_coriolis_functions_match_multibody_plant():
    for params in (P, HEAVIER):
        plant, context, _ = plant_and_context(params)
        for _ in range(30):
            x = random_state()
            plant.SetPositionsAndVelocities(context, x)
            np.testing.assert_allclose(
                np.array(mass_matrix(params, x[1])), plant.CalcMassMatrix(context), rtol=1e-13
            )
            np.testing.assert_allclose(
                coriolis_times_velocity(params, x[1], x[2], x[3]),
                plant.CalcBiasTerm(context),
                rtol=1e-12,
                atol=1e-12,
            )


def simulate_free(arm_kind, x0, t_end, log_period):
    """Zero torque from x0 for t_end [s]; returns the state log (times, samples)."""
    builder = DiagramBuilder()
    if arm_kind == "analytic":
        arm = builder.AddNamedSystem("arm", AnalyticScaraArm(params=ArmParameters()))
        state = arm.GetOutputPort("state")
    else:
        arm = AddScaraArm(builder)
        state = arm.get_state_output_port()
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(2)))
    builder.Connect(zero.get_output_port(), arm.GetInputPort("actuation"))
    builder.Connect(zero.get_output_port(), arm.GetInputPort("applied_generalized_force"))
    logger = LogVectorOutput(state, builder, publish_period=log_period)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    arm_context = arm.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    if arm_kind == "analytic":
        arm.SetPositions(arm_context, x0[:2])
        arm_context.get_mutable_continuous_state_vector().SetAtIndex(2, x0[2])
        arm_context.get_mutable_continuous_state_vector().SetAtIndex(3, x0[3])
    else:
        arm.SetPositionsAndVelocities(arm_context, x0)
    simulator.get_mutable_integrator().set_target_accuracy(1e-12)
    simulator.AdvanceTo(t_end)
    log = logger.FindLog(simulator.get_context())
    return log.sample_times(), log.data()


@pytest.fixture(scope="module")
def free_runs():
    x0 = np.array([0.3, 1.0, 2.0, -3.0])  # rad, rad/s
    return {
        kind: simulate_free(kind, x0, t_end=1.0, log_period=1e-4)
        for kind in ("analytic", "multibody")
    }


def test_free_motion_matches_multibody_plant(free_runs):
    t_a, x_a = free_runs["analytic"]
    t_m, x_m = free_runs["multibody"]
    assert t_a[-1] == pytest.approx(1.0) and t_m[-1] == pytest.approx(1.0)
    # The arm really moved (≫ the tolerance), so agreement is not just x0 == x0.
    assert np.max(np.abs(x_a[:, -1] - x_a[:, 0])) > 0.1
    np.testing.assert_allclose(x_a[:, -1], x_m[:, -1], atol=1e-8)
    np.testing.assert_allclose(x_a, x_m, atol=1e-8)


def test_free_motion_loses_kinetic_energy_only_to_viscous_damping(free_runs):
    t, x = free_runs["analytic"]
    E = np.array([kinetic_energy_table(x[:, k]) for k in range(x.shape[1])])  # J
    assert E[-1] < E[0]
    assert np.all(np.diff(E) <= 1e-12 * E[0])  # dE/dt = −B1·q̇1² − B2·q̇2² ≤ 0
    dissipation = B1 * x[2] ** 2 + B2 * x[3] ** 2  # W
    dissipated = np.trapezoid(dissipation, t)  # J
    # Trapezoid error at a 0.1 ms log against time constants ≥ 0.1 s is ~1e-7 relative.
    assert E[0] - E[-1] == pytest.approx(dissipated, rel=1e-6)
    assert E[0] - E[-1] > 0.5 * E[0]  # and the check is not about a negligible loss


def test_state_output_has_no_direct_feedthrough():
    arm = AnalyticScaraArm(params=ArmParameters())
    state = arm.GetOutputPort("state").get_index()
    for name in ("actuation", "applied_generalized_force"):
        assert not arm.HasDirectFeedthrough(arm.GetInputPort(name).get_index(), state)
    assert not arm.HasAnyDirectFeedthrough()


def test_ports_and_state_output_mirror_the_multibody_plant():
    arm = AnalyticScaraArm(params=ArmParameters())
    plant, _, _ = plant_and_context(ArmParameters())
    assert arm.GetInputPort("actuation").size() == plant.get_actuation_input_port().size()
    assert (
        arm.GetInputPort("applied_generalized_force").size()
        == plant.get_applied_generalized_force_input_port().size()
    )
    assert arm.GetOutputPort("state").size() == plant.get_state_output_port().size() == 4
    context = arm.CreateDefaultContext()
    context.SetContinuousState([0.1, -0.2, 0.3, -0.4])
    np.testing.assert_array_equal(arm.GetOutputPort("state").Eval(context), [0.1, -0.2, 0.3, -0.4])


def test_SetPositions_sets_angles_and_keeps_velocities():
    arm = AnalyticScaraArm(params=ArmParameters())
    context = arm.CreateDefaultContext()
    context.SetContinuousState([0.0, 0.0, 1.5, -0.5])
    arm.SetPositions(context, [0.7, -1.3])
    np.testing.assert_array_equal(
        context.get_continuous_state_vector().CopyToVector(), [0.7, -1.3, 1.5, -0.5]
    )
    with pytest.raises(ValueError, match="expected 2 joint angles"):
        arm.SetPositions(context, [0.1, 0.2, 0.3])


def test_parameters_are_copied_at_construction():
    params = ArmParameters()
    arm = AnalyticScaraArm(params=params)
    context = arm.CreateDefaultContext()
    context.SetContinuousState([0.0, 0.5, 1.0, 1.0])
    set_inputs(arm, context, [20.0, 5.0], [0.0, 0.0])
    before = arm.EvalTimeDerivatives(context).CopyToVector()
    params.m2, params.B1, params.tau2_max = 10.0, 30.0, 1.0
    context.SetContinuousState([0.0, 0.5, 1.0, 1.0])  # invalidates the cached derivatives
    np.testing.assert_array_equal(arm.EvalTimeDerivatives(context).CopyToVector(), before)


def test_non_positive_torque_capacity_is_refused():
    with pytest.raises(ValueError, match=r"^ArmParameters\.tau2_max = 0\.0: must be > 0 N·m$"):
        AnalyticScaraArm(params=dataclasses.replace(ArmParameters(), tau2_max=0.0))
