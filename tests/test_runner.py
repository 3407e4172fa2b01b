"""The runner every study shares: rows round-trip through results.csv, jobs that fail
before they are sent, simulate_scenarios in and out of process, and the one row."""

import json
import math

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.cli import main as cli_main
from contour_tracking.diagrams.metrics import ROW, WALL_TIME, compute_metrics, metrics_row
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import runner

SHORT = ["duration=0.5"]
ODD = {"inf [-]": math.inf, "list [N·m]": [0.1, 1e-17], "none [s]": None, "flag": True}


def odd_worker(scenario) -> dict:
    """Values of every kind a row holds, without simulating."""
    return {"status": "ok", "message": f"k_wall {scenario.wall.k_wall:g}", **ODD}


def test_rows_come_back_from_the_table_as_they_left_the_worker(tmp_path):
    jobs = [runner.job({"wall": k}, ("thesis_ch3", [f"wall.k_wall={k}"])) for k in (1e4, 2e4)]
    bad = runner.job({"wall": "bad"}, ("thesis_ch3", ["wall.k_wall=-5"]))
    kwargs = {"worker": odd_worker, "columns": list(ODD), "workers": 1, "progress": False}
    outcome = runner.run_jobs([*jobs, bad], tmp_path, **kwargs)
    ok, other, failed = outcome.rows
    assert {k: ok[k] for k in ODD} == ODD and other["message"] == "k_wall 20000"
    # An override the scenario refuses fails that job, before any worker, naming the field.
    assert failed["status"] == "failed" and "wall.k_wall" in failed["message"]
    assert all(failed[k] is None for k in ODD)
    again = runner.run_jobs([*jobs, bad], tmp_path, **kwargs)
    assert again.executed == 0 and again.rows == outcome.rows
    with pytest.raises(runner.RunnerError, match="1 of 3 runs failed"):
        again.require_no_failures()


def test_a_table_resumes_across_a_new_field_but_not_a_changed_value(tmp_path):
    jobs = [runner.job({"wall": "a"}, ("thesis_ch3", ["wall.k_wall=2e4"]))]
    kwargs = {"worker": odd_worker, "columns": list(ODD), "workers": 1, "progress": False}
    runner.run_jobs(jobs, tmp_path, **kwargs)
    recorded = tmp_path / "scenarios" / "thesis_ch3.yaml"
    text = recorded.read_text()
    # As a table written before references.force_profile existed: the same scenario.
    assert "  force_profile: null\n" in text
    recorded.write_text(text.replace("  force_profile: null\n", ""))
    assert runner.run_jobs(jobs, tmp_path, **kwargs).executed == 0
    # A value that differs is a different scenario: refused, naming the line.
    recorded.write_text(text.replace("k_wall: 100000.0", "k_wall: 200000.0"))
    with pytest.raises(runner.RunnerError, match="different thesis_ch3.*k_wall: 200000.0"):
        runner.run_jobs(jobs, tmp_path, **kwargs)


def test_simulate_scenarios_in_process_and_on_workers_agree():
    specs = [("thesis_ch3", SHORT), ("thesis_ch4", SHORT)]
    here = runner.simulate_scenarios(specs, workers=1)
    there = runner.simulate_scenarios(specs, workers=2)
    for a, b in zip(here, there, strict=True):
        assert np.array_equal(a.logs["F_N"], b.logs["F_N"])
    assert not np.array_equal(here[0].logs["F_N"], here[1].logs["F_N"])


def test_the_row_is_compute_metrics_flat():
    logs = simulate(load_scenario("thesis_ch3", ["duration=1"])).logs
    metrics = compute_metrics(logs)
    row = metrics_row(metrics)
    assert list(row) == [c.name for c in ROW]
    assert row["F_N_min [N]"] == metrics["normal_force"]["min"]
    assert row["window_start [s]"] == metrics["window"][0]
    assert row["tangential_error_rms [m]"] == metrics["tangential_position_error"]["rms"]


def test_metrics_json_and_the_summary_use_the_rows_names(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        cli_main(["run", "thesis_ch3", "--set", "duration=1", "--no-figures", "--out", str(out)])
        == 0
    )
    row = json.loads((out / "metrics.json").read_text())["row"]
    assert list(row) == [*(c.name for c in ROW), WALL_TIME]
    printed = capsys.readouterr().out
    assert f"F_N_min [N] {row['F_N_min [N]']:.4g}" in printed
    assert all(c.name in printed for c in ROW)
