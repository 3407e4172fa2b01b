"""The three baseline controllers (impedance, admittance, parallel force/position) on the
controller contract: closed-loop runs on the thesis line and the convex circle, the
contract and its timing, one hand-computed sample per law, and their parameter checks.

The hand-computed samples write the tip, the Jacobian and the circle's frame out here
from l1, l2 and the circle's centre and radius, independently of systems.kinematics and
systems.contour.
"""

import functools
import math

import numpy as np
import pytest

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.admittance_controller import (
    AdmittanceController,
    AdmittanceControllerParameters,
)
from contour_tracking.systems.contour import Circle
from contour_tracking.systems.controller_contract import check_controller, feeds_through
from contour_tracking.systems.impedance_controller import (
    ImpedanceController,
    ImpedanceControllerParameters,
)
from contour_tracking.systems.kinematics import inverse_kinematics
from contour_tracking.systems.parallel_controller import (
    ParallelController,
    ParallelControllerParameters,
)
from contour_tracking.systems.parameter_checks import ParameterError
from contour_tracking.systems.port_layout import NamedPorts
from contour_tracking.systems.task_frame import EstimatedFrame

L1, L2 = 0.4, 0.28  # m, Table 3.1.1
T = 0.002  # s
OVERRIDES = ["friction=!NoFriction {}", "feedforward=!NoFeedforward {}"]
LAWS = {
    "impedance": (ImpedanceController, ImpedanceControllerParameters),
    "admittance": (AdmittanceController, AdmittanceControllerParameters),
    "parallel": (ParallelController, ParallelControllerParameters),
}
TAIL = 2.0  # s, the end of the run over which the steady force error is averaged


def make(law, wall=None, **params):
    cls, params_type = LAWS[law]
    wall = wall if wall is not None else load_scenario("thesis_ch3").wall.geometry()
    return NamedPorts(cls(l1=L1, l2=L2, wall=wall, params=params_type(**params)))


@functools.cache
def run(law: str, scenario_name: str, estimated: bool = False, extra: tuple = ()):
    """(logs, metrics) of a 10 s closed-loop run, shared by the tests of this module."""
    scenario = load_scenario(scenario_name, [*OVERRIDES, *extra])
    surface = scenario.wall.geometry()
    cls, params_type = LAWS[law]
    params = params_type(frame=EstimatedFrame()) if estimated else params_type()

    def factory(s):
        return cls(l1=s.arm.l1, l2=s.arm.l2, wall=surface, params=params)

    result = simulate(scenario, build_diagram(scenario, controller=factory))
    metrics = compute_metrics(result.logs, diverged=result.diverged is not None)
    return result.logs, metrics


def tail_force_error(logs) -> float:
    """Mean |F_ref − F_N| [N] over the last TAIL seconds."""
    tail = logs["t"] >= logs["t"][-1] - TAIL
    return float(np.mean(np.abs(logs["F_ref"] - logs["F_N"])[tail]))


def tail_force(logs) -> float:
    tail = logs["t"] >= logs["t"][-1] - TAIL
    return float(np.mean(logs["F_N"][tail]))


# --- Closed loop ----------------------------------------------------------------------


@pytest.mark.parametrize("law", ["admittance", "parallel"])
def test_a_force_integral_holds_the_reference_on_the_thesis_line(law):
    logs, metrics = run(law, "thesis_ch3")
    assert metrics["status"] == "ok"
    assert logs["t"][-1] == pytest.approx(10.0)
    # The integral removes the static force error: within 0.2 N at the end.
    assert tail_force_error(logs) < 0.2


def test_impedance_presses_with_the_reference_on_the_nominal_wall():
    logs, metrics = run("impedance", "thesis_ch3")
    assert metrics["status"] == "ok"
    # On the nominal stiffness the series springs give F_N = ref_n exactly at rest; the
    # references stop at 6 s and the transients decay within a fraction of a second,
    # so over 8-10 s only the integrator's error remains.
    assert tail_force_error(logs) < 0.01


def test_impedance_has_the_series_spring_error_on_another_wall():
    # A wall twice as stiff as the law's nominal one: K_n·(d − δ) = k·δ with
    # d = ref_n·(1/K_n + 1/k_nominal) gives F_N = ref_n·k·(k_nominal + K_n) /
    # (k_nominal·(K_n + k)), which no integral corrects.
    logs, metrics = run("impedance", "thesis_ch3", extra=("wall.k_wall=2e5",))
    assert metrics["status"] == "ok"
    K_n, k_nominal, k, ref_n = 2000.0, 1e5, 2e5, 10.0
    expected = ref_n * k * (k_nominal + K_n) / (k_nominal * (K_n + k))
    assert expected - ref_n == pytest.approx(0.099, abs=1e-3)  # presses a little harder
    assert tail_force(logs) == pytest.approx(expected, abs=0.01)


@pytest.mark.parametrize("law", list(LAWS))
def test_each_law_keeps_contact_on_the_convex_circle(law):
    logs, metrics = run(law, "circle_convex")
    assert metrics["status"] == "ok"
    assert metrics["lift_offs_after_bouncing"] == 0
    assert np.all(logs["F_N"][logs["t"] >= metrics["window"][0]] > 0.0)
    assert tail_force_error(logs) < 0.2
    # The tool follows the reference round the arc: at rest at the end, within 1 mm.
    assert abs(logs["e_s"][-1]) < 1e-3


def test_parallel_with_the_estimated_frame_keeps_contact_on_the_convex_circle():
    logs, metrics = run("parallel", "circle_convex", estimated=True)
    assert metrics["status"] == "ok"
    assert metrics["lift_offs_after_bouncing"] == 0
    assert tail_force_error(logs) < 0.2
    # The estimate follows the disc's normal (logged when a task_frame output exists).
    assert metrics["normal_angle_error"]["max_abs"] < 5.0
    assert abs(logs["e_s"][-1]) < 1e-3


# --- The contract -----------------------------------------------------------------------


SYSTEMS = {
    **{law: functools.partial(make, law) for law in LAWS},
    "parallel estimated": functools.partial(make, "parallel", frame=EstimatedFrame()),
}


@pytest.mark.parametrize("law", list(SYSTEMS))
def test_every_output_is_held_state_and_the_contract_is_kept(law):
    system = SYSTEMS[law]()
    check_controller(system, period=T, tuned=False)
    names = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    expected = ["joint_torque_command", "tracking_errors"]
    assert names == ([*expected, "task_frame"] if "estimated" in law else expected)
    for name in names:
        assert not feeds_through(system, name), name
    inputs = {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}
    assert inputs == {"arm_state", "force_measured", "references"}
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert (timing.period_sec(), timing.offset_sec()) == (T, 0.0)


# --- One sample of each law, by hand, on the convex circle -------------------------------

CIRCLE = Circle(centre=[0.6, 0.3], radius=0.1, solid="disc", start_angle=math.pi)
CENTRE, R = np.array([0.6, 0.3]), 0.1
Q = inverse_kinematics(0.5012, 0.3152, L1, L2, -1)  # tip just inside the disc, above o
QDOT = (0.03, -0.05)  # rad/s
REF_N, REF_T, REF_S = 10.0, 0.01, 0.02  # N, m/s, m


def tip_and_jacobian(q1, q2):
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    p = np.array([L1 * c1 + L2 * c12, L1 * s1 + L2 * s12])
    return p, np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])


def circle_at(s):
    """(c, n_c, t_c) at arc length s from the disc's leftmost point, clockwise."""
    angle = math.pi - s / R
    n = np.array([math.cos(angle), math.sin(angle)])
    return CENTRE + R * n, n, np.array([n[1], -n[0]])


P, J = tip_and_jacobian(*Q)
V = J @ np.array(QDOT)  # ṗ
N = (P - CENTRE) / np.linalg.norm(P - CENTRE)  # the disc's outward normal at the tip
TAN = np.array([N[1], -N[0]])
S = R * (math.pi - math.atan2(P[1] - CENTRE[1], P[0] - CENTRE[0]))  # the tip's arc length
F = 8.0 * N + 0.6 * TAN  # N, the measured force on the tool: F_N = 8 N
E_F = REF_N - 8.0
ERRORS = [REF_T - TAN @ V, E_F, REF_S - S]


def sampled(law, steps=1, force=F, **params):
    system = make(law, wall=CIRCLE.geometry(), **params)
    context = system.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(context, [*Q, *QDOT])
    system.GetInputPort("force_measured").FixValue(context, list(force))
    system.GetInputPort("references").FixValue(context, [REF_N, REF_T, REF_S])
    for _ in range(steps):
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))

    def out(name):
        return system.GetOutputPort(name).Eval(context)

    return out


def test_the_sample_sits_where_the_frames_differ():
    _, n_c, _ = circle_at(REF_S)
    assert 0.01 < S < 0.02 and N @ n_c < 0.9999  # the tip's normal is not s_ref's
    assert abs(np.linalg.norm(P - CENTRE) - R) < 1e-3


def test_impedance_sample():
    K_n, K_t, D_n, D_t, k_wall = 2000.0, 2000.0, 100.0, 100.0, 1e5
    c, n_c, t_c = circle_at(REF_S)
    d = REF_N * (1.0 / K_n + 1.0 / k_wall)
    x_r, v_r = c - d * n_c, REF_T * t_c
    F_cmd = (
        K_n * ((x_r - P) @ N) * N
        + K_t * ((x_r - P) @ TAN) * TAN
        + D_n * ((v_r - V) @ N) * N
        + D_t * ((v_r - V) @ TAN) * TAN
    )
    out = sampled("impedance")
    np.testing.assert_allclose(out("joint_torque_command"), J.T @ F_cmd, rtol=1e-9)
    np.testing.assert_allclose(out("tracking_errors"), ERRORS, rtol=1e-9, atol=1e-15)


def test_admittance_samples_accumulate_the_force_integral():
    K_p, K_d, k_P, k_I = 5000.0, 150.0, 1e-4, 1e-3
    c, n_c, t_c = circle_at(REF_S)
    for k in (1, 2):  # the same inputs twice: Σ e_F·T = k·T·e_F
        shift = k_P * E_F + k_I * k * T * E_F
        F_cmd = K_p * (c - shift * n_c - P) + K_d * (REF_T * t_c - V)
        out = sampled("admittance", steps=k)
        np.testing.assert_allclose(out("joint_torque_command"), J.T @ F_cmd, rtol=1e-9)
    np.testing.assert_allclose(out("tracking_errors"), ERRORS, rtol=1e-9, atol=1e-15)


def test_parallel_samples_accumulate_the_force_integral():
    K_pt, K_pn, K_d, k_PF, k_IF = 2000.0, 200.0, 100.0, 0.5, 5.0
    c, _, _ = circle_at(REF_S)
    for k in (1, 2):
        force = REF_N + k_PF * E_F + k_IF * k * T * E_F
        F_cmd = (
            K_pt * ((c - P) @ TAN) * TAN
            + K_pn * ((c - P) @ N) * N
            + K_d * (REF_T * TAN - V)
            - force * N
        )
        out = sampled("parallel", steps=k)
        np.testing.assert_allclose(out("joint_torque_command"), J.T @ F_cmd, rtol=1e-9)
    np.testing.assert_allclose(out("tracking_errors"), ERRORS, rtol=1e-9, atol=1e-15)


def test_parallel_estimated_first_sample_uses_the_approach_frame():
    # No force yet (below the frame's threshold): n̂ is the approach normal (−1, 0),
    # t̂ = (0, 1), ŝ starts at s_ref, so x_r = p + e_s·t̂ = p and e_F = ref_n.
    K_d, k_PF, k_IF = 100.0, 0.5, 5.0
    n_hat, t_hat = np.array([-1.0, 0.0]), np.array([0.0, 1.0])
    F_cmd = K_d * (REF_T * t_hat - V) - (REF_N + k_PF * REF_N + k_IF * T * REF_N) * n_hat
    out = sampled("parallel", force=(0.0, 0.0), frame=EstimatedFrame())
    np.testing.assert_allclose(out("joint_torque_command"), J.T @ F_cmd, rtol=1e-9)
    np.testing.assert_allclose(out("tracking_errors"), [REF_T - V[1], REF_N, 0.0], atol=1e-15)
    np.testing.assert_allclose(out("task_frame"), [-1.0, 0.0, math.pi, REF_S], atol=1e-15)


def test_parallel_estimated_second_sample_springs_along_the_tangent_only():
    # Still no force: n̂ stays (−1, 0); ŝ integrates ṗ·t̂ over the period; s_ref moved
    # on by 3 mm, so x_r − p = e_s·t̂ with e_s = s_ref − ŝ, and no normal spring.
    K_pt, K_d, k_PF, k_IF = 2000.0, 100.0, 0.5, 5.0
    n_hat, t_hat = np.array([-1.0, 0.0]), np.array([0.0, 1.0])
    system = make("parallel", wall=CIRCLE.geometry(), frame=EstimatedFrame())
    context = system.CreateDefaultContext()
    system.GetInputPort("arm_state").FixValue(context, [*Q, *QDOT])
    system.GetInputPort("force_measured").FixValue(context, [0.0, 0.0])
    for ref_s in (REF_S, REF_S + 0.003):
        system.GetInputPort("references").FixValue(context, [REF_N, REF_T, ref_s])
        context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    s_hat = REF_S + T * (V @ t_hat)
    e_s = REF_S + 0.003 - s_hat
    force = REF_N + k_PF * REF_N + k_IF * 2 * T * REF_N
    F_cmd = K_pt * e_s * t_hat + K_d * (REF_T * t_hat - V) - force * n_hat
    tau = system.GetOutputPort("joint_torque_command").Eval(context)
    np.testing.assert_allclose(tau, J.T @ F_cmd, rtol=1e-9)
    errors = system.GetOutputPort("tracking_errors").Eval(context)
    np.testing.assert_allclose(errors, [REF_T - V[1], REF_N, e_s], rtol=1e-9)


@pytest.mark.parametrize("law", list(LAWS))
def test_torque_limits_saturate_the_command(law):
    unlimited = sampled(law)("joint_torque_command")
    limits = 0.5 * np.abs(unlimited)  # both joints clipped
    limited = sampled(law, torque_limits=limits.tolist())("joint_torque_command")
    np.testing.assert_allclose(limited, np.sign(unlimited) * limits, rtol=1e-12)


# --- Parameters ---------------------------------------------------------------------------


@pytest.mark.parametrize("law", ["impedance", "admittance"])
def test_a_law_on_the_contour_model_refuses_the_estimated_frame(law):
    _, params_type = LAWS[law]
    errors = params_type(frame=EstimatedFrame()).errors("controller")
    assert [e.path for e in errors] == ["controller.frame"]
    assert "needs the known contour" in str(errors[0])
    name = params_type.__name__
    with pytest.raises(ParameterError, match=rf"^{name}\.frame = '!EstimatedFrame': must be "):
        make(law, frame=EstimatedFrame())
    assert params_type().errors("controller") == []


@pytest.mark.parametrize(
    ("law", "field", "value"),
    [
        ("impedance", "stiffness_normal", 0.0),  # d divides by K_n
        ("impedance", "damping_tangent", -1.0),
        ("impedance", "wall_stiffness", 0.0),
        ("admittance", "force_integral", -1e-3),
        ("admittance", "stiffness", math.nan),
        ("parallel", "stiffness_normal", -200.0),
        ("parallel", "period", 0.0),
        ("parallel", "torque_limits", [200.0, 0.0]),
        ("admittance", "torque_limits", [200.0]),
        ("impedance", "torque_limits", [200.0, math.inf]),
    ],
)
def test_a_parameter_out_of_range_is_named(law, field, value):
    _, params_type = LAWS[law]
    errors = params_type(**{field: value}).errors("controller")
    assert [e.path for e in errors] == [f"controller.{field}"]
    with pytest.raises(ParameterError, match=rf"^{params_type.__name__}\.{field} = "):
        make(law, **{field: value})
