"""The chapter 3 experiment end to end: contact, the force band, the tangential move."""

import json

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate, start_positions
from contour_tracking.diagrams.cli import EXIT_BAD_INPUT, EXIT_DIVERGED, main
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario

# Without friction, and at a pose where the frictionless loop keeps contact (at the
# calibrated pose it bounces without friction: docs/calibration.md).
FRICTIONLESS = ["friction=!NoFriction {}", "start.tip=[0.47, 0.2]", "start.elbow_sign=1"]


@pytest.fixture(scope="module")
def ch3():
    scenario = load_scenario("thesis_ch3")
    result = simulate(scenario)
    assert result.diverged is None
    return scenario, result.logs


@pytest.fixture(scope="module")
def ch3_frictionless():
    scenario = load_scenario("thesis_ch3", FRICTIONLESS)
    return scenario, simulate(scenario).logs


def after_transient(logs):
    return logs["t"] >= compute_metrics(logs)["window"][0]


def static_force_balance(scenario):
    """F_N at rest on the wall without friction: with k_If = 0 the normal command is
    k_F·ref + k_Pf·(ref − F_N) and must equal F_N, so F_N = (k_F + k_Pf)·ref / (1 + k_Pf)
    (11.67 N for Tables 3.2.1-3.2.2)."""
    c, ref = scenario.controller, scenario.references.normal_force
    return (scenario.feedforward.k_F + c.k_Pf) * ref / (1 + c.k_Pf)


def friction_force_bounds(scenario):
    """Largest normal and tangential tip forces [N] the joint Coulomb friction can hold:
    at rest, friction torques τ_f (|τ_fi| ≤ F_ci) balance a tip force F = J_M⁻ᵀ τ_f (at
    the start pose; the 5 cm move changes J_M little)."""
    arm = scenario.arm
    q1, q2 = start_positions(scenario)
    J = np.array(
        [
            [-arm.l1 * np.sin(q1) - arm.l2 * np.sin(q1 + q2), -arm.l2 * np.sin(q1 + q2)],
            [arm.l1 * np.cos(q1) + arm.l2 * np.cos(q1 + q2), arm.l2 * np.cos(q1 + q2)],
        ]
    )
    force_per_torque = np.linalg.inv(J).T
    Fc = np.array([scenario.friction.Fc1, scenario.friction.Fc2])
    normal, tangent = np.array([-1.0, 0.0]), np.array([0.0, 1.0])  # the thesis wall
    return np.abs(normal @ force_per_torque) @ Fc, np.abs(tangent @ force_per_torque) @ Fc


def test_logs_are_sampled_every_2_ms_over_the_whole_run(ch3):
    scenario, logs = ch3
    np.testing.assert_allclose(np.diff(logs["t"]), 0.002, rtol=1e-9)
    assert logs["t"][-1] == pytest.approx(scenario.duration)
    assert logs["q"].shape == (len(logs["t"]), 2) and logs["tau"].shape == logs["q"].shape


def test_tool_starts_off_the_wall_and_reaches_it(ch3):
    scenario, logs = ch3
    assert logs["x"][0] == pytest.approx(0.47) and logs["F_N"][0] == 0.0
    # 3 cm at rest under a ~15-35 N push on ~1-2 kg of effective mass: well under 0.5 s.
    assert 0.0 < compute_metrics(logs)["first_contact_time"] < 0.5


def test_without_friction_the_force_settles_at_the_control_laws_balance(ch3_frictionless):
    scenario, logs = ch3_frictionless
    balance = static_force_balance(scenario)
    after = after_transient(logs)
    assert np.mean(logs["F_N"][after]) == pytest.approx(balance, abs=0.1)
    assert np.all(np.abs(logs["F_N"][after] - balance) < 0.5)


def test_with_friction_the_force_stays_within_what_friction_can_shift(ch3):
    scenario, logs = ch3
    # At rest, friction holding a normal tip force f shifts the balance by f / (1 + k_Pf).
    # Stick and slip switch that force abruptly; an underdamped second-order loop's step
    # response overshoots by less than 100 %, so the force stays within twice the shift.
    normal_bound, _ = friction_force_bounds(scenario)
    shift = normal_bound / (1 + scenario.controller.k_Pf)
    F = logs["F_N"][after_transient(logs)]
    assert np.all(F > 0.0)  # the tool never leaves the wall
    assert np.all(np.abs(F - static_force_balance(scenario)) < 2 * shift)


def test_tool_follows_the_tangential_move(ch3):
    scenario, logs = ch3
    ref, y0 = scenario.references, scenario.start.tip[1]
    assert logs["s_ref"][-1] == pytest.approx(y0 + ref.distance)
    # To slide, the velocity loop's integral (k_Iv = 100 N/m on the position error) must
    # overcome the tangential force friction can hold, so the lag is at most that force
    # over k_Iv (1.5 cm at the thesis pose), plus 2 mm for the proportional transient.
    _, tangential_bound = friction_force_bounds(scenario)
    lag_bound = tangential_bound / scenario.controller.k_Iv + 0.002
    assert np.max(np.abs(logs["e_s"][after_transient(logs)])) < lag_bound
    assert logs["y"][-1] - y0 == pytest.approx(ref.distance, abs=lag_bound)


def test_cli_run_writes_the_folder(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "thesis_ch3", "--set", "duration=1.0", "--no-figures", "--out", str(out)])
    assert code == 0
    with np.load(out / "log.npz") as log:
        keys = {"t", "q", "x", "y", "s", "s_ref", "F_N", "F_ref", "tau", "u_pid", "k_V", "k_F"}
        assert keys <= set(log.files)
        assert log["t"][-1] == pytest.approx(1.0)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] and metrics["real_time_factor"] > 0
    assert (out / "diagram.dot").read_text().startswith("digraph")
    assert "duration: 1.0" in (out / "scenario.yaml").read_text()


def test_cli_bad_field_is_one_line_and_a_distinct_exit_code(tmp_path, capsys):
    code = main(["run", "thesis_ch3", "--set", "wall.k_wal=1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == EXIT_BAD_INPUT
    assert err.startswith("error: ") and "wall.k_wal: unknown key" in err
    assert "Traceback" not in err


def test_cli_divergence_keeps_the_logs_and_says_when(tmp_path, capsys):
    # Force gain 50x the thesis's with the motor limits lifted: the contact explodes.
    overrides = ["controller.k_Pf=100", "arm.tau1_max=1e6", "arm.tau2_max=1e6"]
    args = ["run", "thesis_ch3", "--no-figures", "--out", str(tmp_path)]
    code = main(args + [a for o in overrides for a in ("--set", o)])
    err = capsys.readouterr().err
    assert code == EXIT_DIVERGED
    assert "simulation diverged at t = " in err and "rad/s" in err
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["complete"] is False
    with np.load(tmp_path / "log.npz") as log:
        assert 0 < log["t"][-1] < 1.0
