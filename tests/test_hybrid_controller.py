"""HybridController against hand-computed control law values (thesis eq. 3.2.3-3.2.13).

The Jacobian and tip position are written out here from l1, l2, independently of
systems.kinematics.
"""

import math

import numpy as np
import pytest

from contour_tracking.systems.hybrid_controller import (
    HybridController,
    HybridControllerParameters,
    LowPassDerivative,
    RawDifference,
)
from contour_tracking.systems.port_layout import NamedPorts
from contour_tracking.systems.wall_line import WallLine

L1, L2 = 0.4, 0.28  # m, Table 3.1.1
T = 0.002  # s, sampling period
THESIS_WALL = WallLine()  # x = 0.5 m, n = (−1, 0), t = (0, +1)

# A pose with the arm bent, and a set of inputs used by several tests.
Q = (0.2, 1.1)  # rad
QDOT = (0.05, -0.1)  # rad/s
F_N = 4.0  # N, measured
REF_N = 10.0  # N
REF_T = 0.01  # m/s
REF_S = 0.3  # m, along the tangent
K_V, K_F = 1.5, 1.5  # feedforward gains, Table 3.2.1


def jacobian(q1, q2):
    """J_M by hand: rows d(x, y)/d(q1, q2) of x = l1 c1 + l2 c12, y = l1 s1 + l2 s12."""
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    return np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def tip(q1, q2):
    return np.array(
        [L1 * math.cos(q1) + L2 * math.cos(q1 + q2), L1 * math.sin(q1) + L2 * math.sin(q1 + q2)]
    )


def make(wall=THESIS_WALL, **params):
    """The controller with its named ports (systems/port_layout.py) and a context."""
    law = HybridController(l1=L1, l2=L2, wall=wall, params=HybridControllerParameters(**params))
    system = NamedPorts(law)
    return system, system.CreateDefaultContext()


def fix(
    system,
    context,
    q=Q,
    qdot=QDOT,
    F_N=F_N,
    ref_n=REF_N,
    ref_t=REF_T,
    ref_s=REF_S,
    gains=(K_V, K_F),
    normal=THESIS_WALL.outward_normal,
):
    """The inputs; the sensed force is F_N along the wall's outward normal."""
    system.GetInputPort("arm_state").FixValue(context, [*q, *qdot])
    force_measured(system, context, F_N, normal)
    system.GetInputPort("references").FixValue(context, [ref_n, ref_t, ref_s])
    system.GetInputPort("feedforward_gains").FixValue(context, list(gains))


def force_measured(system, context, F_N, normal=THESIS_WALL.outward_normal):
    system.GetInputPort("force_measured").FixValue(context, [F_N * normal[0], F_N * normal[1]])


def step(system, context, n=1):
    for _ in range(n):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def out(system, context, name):
    return np.array(system.GetOutputPort(name).Eval(context))


def first_sample_torque(t, minus_n, k_V=K_V, k_F=K_F):
    """τ after one sample from rest (no derivative yet, ∫e = T·e) with Table 3.2.2 gains."""
    J = jacobian(*Q)
    e_V = REF_T - t @ (J @ np.array(QDOT))  # m/s
    e_F = REF_N - F_N  # N
    u_V = 1000.0 * e_V + 100.0 * T * e_V  # N, k_Pv·e_V + k_Iv·T·e_V
    u_F = 2.0 * e_F + 0.0 * T * e_F  # N, k_Pf·e_F + k_If·T·e_F
    F = (u_V + k_V * REF_T) * t + (u_F + k_F * REF_N) * minus_n  # N
    return J.T @ F, np.array([u_V, u_F]), e_V, e_F


def test_thesis_wall_torque_by_hand():
    system, context = make()
    fix(system, context)
    step(system, context)
    t, minus_n = np.array([0.0, 1.0]), np.array([1.0, 0.0])  # along +y, into x > 0.5
    tau, u_pid, e_V, e_F = first_sample_torque(t, minus_n)
    # On this wall the tip force is (normal command, tangential command).
    J = jacobian(*Q)
    F = np.array([u_pid[1] + K_F * REF_N, u_pid[0] + K_V * REF_T])
    np.testing.assert_allclose(tau, J.T @ F, rtol=1e-12)
    np.testing.assert_allclose(out(system, context, "joint_torque_command"), tau, rtol=1e-12)
    np.testing.assert_allclose(out(system, context, "u_pid"), u_pid, rtol=1e-12)
    # e_V is REF_T minus the y velocity, e_s is REF_S minus the tip's y.
    e_s = REF_S - tip(*Q)[1]  # m
    assert e_V == pytest.approx(REF_T - (J @ np.array(QDOT))[1])
    np.testing.assert_allclose(
        out(system, context, "tracking_errors"), [e_V, e_F, e_s], rtol=1e-12
    )


def test_inclined_wall_torque_by_hand():
    angle = math.radians(30.0)
    n = np.array([-math.cos(angle), -math.sin(angle)])  # outward normal
    t = np.array([n[1], -n[0]])  # n turned 90° clockwise
    minus_n = -n
    system, context = make(wall=WallLine.from_point_normal((0.5, 0.5), n))
    fix(system, context, normal=n)
    step(system, context)
    tau, u_pid, e_V, e_F = first_sample_torque(t, minus_n)
    np.testing.assert_allclose(out(system, context, "joint_torque_command"), tau, rtol=1e-12)
    np.testing.assert_allclose(out(system, context, "u_pid"), u_pid, rtol=1e-12)
    e_s = REF_S - t @ tip(*Q)  # m
    np.testing.assert_allclose(
        out(system, context, "tracking_errors"), [e_V, e_F, e_s], rtol=1e-12
    )


def test_outputs_are_zero_until_the_first_sample():
    system, context = make()
    fix(system, context)
    np.testing.assert_array_equal(out(system, context, "joint_torque_command"), [0.0, 0.0])
    attribute = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert attribute.period_sec() == T and attribute.offset_sec() == 0.0


@pytest.mark.parametrize("k_If", [0.0, 5.0])
def test_integrators_accumulate(k_If):
    system, context = make(k_If=k_If)
    fix(system, context, qdot=(0.0, 0.0))  # at rest: e_V = REF_T = 0.01 m/s
    e_V, e_F = REF_T, REF_N - F_N  # m/s, N; constant, so the derivatives stay 0
    for n in range(1, 6):
        step(system, context)
        u_V = 1000.0 * e_V + 100.0 * n * T * e_V  # N, k_Pv·e_V + k_Iv·(n·T·e_V)
        u_F = 2.0 * e_F + k_If * n * T * e_F  # N
        np.testing.assert_allclose(out(system, context, "u_pid"), [u_V, u_F], rtol=1e-12)
        state = context.get_discrete_state_vector().value()
        memory = state[system.leaf.state_layout.slice("memory")]
        assert memory[0] == pytest.approx(n * T * e_V)  # m, ∫e_V
        assert memory[1] == pytest.approx(n * T * e_F)  # N·s, ∫e_F
    if k_If == 0.0:
        assert out(system, context, "u_pid")[1] == 2.0 * e_F  # no force integrator term


def test_raw_derivative_of_a_force_error_step():
    system, context = make(derivative=RawDifference())
    fix(system, context, qdot=(0.0, 0.0), ref_t=0.0, F_N=REF_N)  # e_V = e_F = 0
    step(system, context)
    np.testing.assert_allclose(out(system, context, "u_pid"), [0.0, 0.0], atol=1e-12)
    force_measured(system, context, 4.0)  # e_F: 0 → 6 N
    step(system, context)
    # k_Pf·6 + k_Df·(6 − 0)/T = 12 + 0.1·3000 N.
    assert out(system, context, "u_pid")[1] == pytest.approx(12.0 + 300.0)
    step(system, context)  # e_F constant again: the difference is 0
    assert out(system, context, "u_pid")[1] == pytest.approx(12.0)


def test_raw_derivative_of_a_velocity_error_step():
    system, context = make(derivative=RawDifference(), k_Iv=0.0)
    fix(system, context, qdot=(0.0, 0.0), ref_t=0.0, F_N=REF_N)
    step(system, context)
    fix(system, context, qdot=(0.0, 0.0), ref_t=0.01, F_N=REF_N)
    step(system, context)
    # k_Pv·0.01 + k_Dv·0.01/T = 10 + 3·5 N.
    assert out(system, context, "u_pid")[0] == pytest.approx(10.0 + 15.0)


def test_no_derivative_kick_at_the_first_sample():
    system, context = make(derivative=RawDifference())
    fix(system, context, qdot=(0.0, 0.0), ref_t=0.0)  # e_F = 6 N at the very first sample
    step(system, context)
    assert out(system, context, "u_pid")[1] == pytest.approx(2.0 * 6.0)  # k_Pf·e_F only


def test_filtered_derivative_step_response():
    cutoff = 20.0  # Hz
    alpha = math.exp(-2.0 * math.pi * cutoff * T)
    system, context = make(derivative=LowPassDerivative(cutoff), k_Df=1.0)
    fix(system, context, qdot=(0.0, 0.0), ref_t=0.0, F_N=REF_N)
    step(system, context)
    force_measured(system, context, 4.0)  # e_F: 0 → 6 N
    for k in range(10):
        step(system, context)
        d = alpha**k * (1.0 - alpha) * 6.0 / T  # N/s, first-order discrete step response
        assert out(system, context, "u_pid")[1] == pytest.approx(2.0 * 6.0 + 1.0 * d)


def test_saturation_clips_large_and_keeps_small_torques():
    limits = (200.0, 40.0)  # N·m
    t, minus_n = np.array([0.0, 1.0]), np.array([1.0, 0.0])
    system, context = make(torque_limits=limits)
    fix(system, context, gains=(K_V, 1000.0))  # a huge normal feedforward
    step(system, context)
    tau, u_pid, _, _ = first_sample_torque(t, minus_n, k_F=1000.0)
    assert abs(tau[0]) > limits[0] and abs(tau[1]) > limits[1]
    expected = np.sign(tau) * np.array(limits)
    np.testing.assert_allclose(out(system, context, "joint_torque_command"), expected)
    np.testing.assert_allclose(out(system, context, "u_pid"), u_pid, rtol=1e-12)

    system, context = make(torque_limits=limits)
    fix(system, context)
    step(system, context)
    tau, _, _, _ = first_sample_torque(t, minus_n)
    assert abs(tau[0]) < limits[0] and abs(tau[1]) < limits[1]
    np.testing.assert_allclose(out(system, context, "joint_torque_command"), tau, rtol=1e-12)


def test_feedforward_gains_scale_the_references():
    angle = math.radians(30.0)
    n = np.array([-math.cos(angle), -math.sin(angle)])
    t = np.array([n[1], -n[0]])
    J = jacobian(*Q)

    def torque_and_u(gains):
        system, context = make(wall=WallLine.from_point_normal((0.5, 0.5), n))
        fix(system, context, gains=gains)
        step(system, context)
        return out(system, context, "joint_torque_command"), out(system, context, "u_pid")

    base, u_base = torque_and_u((1.5, 1.5))
    more_force, u_force = torque_and_u((1.5, 4.0))
    more_velocity, u_velocity = torque_and_u((3.0, 1.5))
    # Raising k_F by 2.5 adds 2.5·ref_n into the wall; raising k_V by 1.5 adds 1.5·ref_t
    # along the tangent. U_PID does not see the feedforward.
    np.testing.assert_allclose(more_force - base, J.T @ (2.5 * REF_N * -n), rtol=1e-9)
    np.testing.assert_allclose(more_velocity - base, J.T @ (1.5 * REF_T * t), rtol=1e-9)
    np.testing.assert_array_equal(u_force, u_base)
    np.testing.assert_array_equal(u_velocity, u_base)


def test_no_output_has_direct_feedthrough():
    system, _ = make()
    assert system.num_input_ports() == 4 and system.num_output_ports() == 3
    for i in range(system.num_input_ports()):
        for j in range(system.num_output_ports()):
            assert not system.HasDirectFeedthrough(i, j), (
                system.get_input_port(i).get_name(),
                system.get_output_port(j).get_name(),
            )


@pytest.mark.parametrize(
    "field, value",
    [
        ("period", 0.0),
        ("period", -0.002),
        ("derivative", LowPassDerivative(0.0)),
        ("derivative", LowPassDerivative(-20.0)),
        ("torque_limits", (200.0, 0.0)),
        ("torque_limits", (-200.0, 40.0)),
        ("k_Pf", -2.0),
        ("k_Dv", float("inf")),
    ],
)
def test_parameter_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=rf"^HybridControllerParameters\.{field}[.\w]* = "):
        make(**{field: value})
