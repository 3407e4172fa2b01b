"""The chapter 3 experiment end to end: contact, the force band, the tangential move."""

import json

import numpy as np
import pytest

from diagrams.build import simulate
from diagrams.cli import EXIT_BAD_INPUT, EXIT_DIVERGED, main
from diagrams.metrics import compute_metrics
from diagrams.scenario import load_scenario


@pytest.fixture(scope="module")
def ch3():
    scenario = load_scenario("thesis_ch3")
    result = simulate(scenario)
    assert result.diverged is None
    return scenario, result.logs


def test_logs_are_sampled_every_2_ms_over_the_whole_run(ch3):
    scenario, logs = ch3
    np.testing.assert_allclose(np.diff(logs["t"]), 0.002, rtol=1e-9)
    assert logs["t"][-1] == pytest.approx(scenario.duration)
    assert logs["q"].shape == (len(logs["t"]), 2) and logs["tau"].shape == logs["q"].shape


def test_tool_starts_off_the_wall_and_reaches_it(ch3):
    scenario, logs = ch3
    assert logs["x"][0] == pytest.approx(0.47) and logs["F_N"][0] == 0.0
    metrics = compute_metrics(logs)
    # 3 cm at rest under a ~15-35 N push on ~1-2 kg of effective mass: well under 0.5 s.
    assert 0.0 < metrics["first_contact_time"] < 0.5


def test_normal_force_holds_the_static_balance_of_the_control_law(ch3):
    scenario, logs = ch3
    c, k_F, ref = scenario.controller, scenario.feedforward.k_F, scenario.references.normal_force
    # At rest on the wall, with k_If = 0: F = k_F·ref + k_Pf·(ref − F), so
    # F = (k_F + k_Pf)·ref / (1 + k_Pf) = 11.67 N for Table 3.2.1-3.2.2 (joint friction
    # and the tangential move perturb it only through the arm's small tangential forces).
    balance = (k_F + c.k_Pf) * ref / (1 + c.k_Pf)
    after = logs["t"] >= compute_metrics(logs)["window"][0]
    assert np.mean(logs["F_N"][after]) == pytest.approx(balance, abs=0.5)
    assert np.all(np.abs(logs["F_N"][after] - balance) < 5.0)


def test_tool_follows_the_tangential_move(ch3):
    scenario, logs = ch3
    ref = scenario.references
    y0 = scenario.start.tip[1]
    assert logs["y_ref"][-1] == pytest.approx(y0 + ref.distance)
    # The velocity loop (k_Iv = 100 N/m on the position error) keeps the tool within a
    # centimetre of the reference: the thesis's band (−0.01 m, 0.01 m).
    after = logs["t"] >= compute_metrics(logs)["window"][0]
    assert np.max(np.abs(logs["e_s"][after])) < 0.01
    assert logs["y"][-1] - y0 == pytest.approx(ref.distance, abs=0.005)


def test_cli_run_writes_the_folder(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "thesis_ch3", "--set", "duration=1.0", "--no-figures", "--out", str(out)])
    assert code == 0
    with np.load(out / "log.npz") as log:
        keys = {"t", "q", "x", "y", "y_ref", "F_N", "F_ref", "tau", "u_pid", "k_V", "k_F"}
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
