"""The log schema (diagrams/log_schema.py): the logs a run returns are the schema's
signals with the schema's columns, bad logs are refused by name, and the site's table
is the schema."""

import importlib.util
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.log_schema import (
    LOG_SIGNALS,
    SCHEMA_KEY,
    SIGNALS,
    check_logs,
    markdown_table,
    read_log,
    write_log,
)
from contour_tracking.diagrams.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
LOGS_PAGE = ROOT / "docs" / "reference" / "logs.md"


@pytest.fixture(scope="module")
def fuzzy_logs():
    overrides = [
        "duration=0.2",
        "controller.frame=!EstimatedFrame {}",
        "approach=!GuardedApproach {}",
        "loop.velocity_cutoff=100",  # the measured state's signals
    ]
    return simulate(load_scenario("thesis_ch4", overrides)).logs


def test_a_fuzzy_run_logs_every_signal_of_the_schema(fuzzy_logs):
    # The hybrid controller with the fuzzy tuner and an estimated frame, behind a guarded
    # approach, with the loop's velocity estimate (the measured state's signals), has
    # every optional port but a torque feedforward's (tau_ff: test_feedforward_peers.py).
    assert set(fuzzy_logs) == set(SIGNALS) - {"tau_ff"}
    rows = fuzzy_logs["t"].size
    for signal in LOG_SIGNALS:
        if signal.name not in fuzzy_logs:
            continue
        values = fuzzy_logs[signal.name]
        assert values.shape == ((rows, len(signal.columns)) if signal.columns else (rows,))


def test_constant_gains_log_no_chattering_of_a_tuner():
    logs = simulate(load_scenario("thesis_ch3", ["duration=0.1"])).logs
    assert "gamma" not in logs and np.all(logs["k_F"] == 1.5)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda logs: logs.update(wrench=np.zeros(3)), "'wrench' is not in the log schema"),
        (lambda logs: logs.update(tau=np.zeros((3, 1))), "'tau' has 1 columns, the schema 2"),
        (lambda logs: logs.pop("F_N"), "logs lack F_N"),
    ],
)
def test_logs_off_the_schema_are_refused(fuzzy_logs, change, message):
    logs = dict(fuzzy_logs)
    change(logs)
    with pytest.raises(ValueError, match=message):
        check_logs(logs)


def test_the_site_page_shows_the_schema_as_generated(tmp_path):
    # The site's log page includes the table the build generates from the schema; no
    # copy of it is kept by hand anywhere.
    spec = importlib.util.spec_from_file_location("reference", ROOT / "docs/generate_reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    written = {path.name: path for path in reference.write(tmp_path)}
    assert "```{include} generated/log_schema.md" in LOGS_PAGE.read_text()
    assert written["log_schema.md"].read_text() == markdown_table()
    assert "| `F_N` | 1 | N |" in markdown_table()


def test_log_npz_carries_the_schema_of_its_signals(fuzzy_logs, tmp_path):
    path = tmp_path / "log.npz"
    write_log(path, fuzzy_logs)
    with np.load(path) as raw:
        carried = json.loads(str(raw[SCHEMA_KEY]))
    assert [entry["name"] for entry in carried] == list(fuzzy_logs)
    assert {entry["name"]: entry["unit"] for entry in carried}["F_N"] == "N"
    back = read_log(path)
    assert back.keys() == fuzzy_logs.keys()
    for name in fuzzy_logs:
        np.testing.assert_array_equal(back[name], fuzzy_logs[name])


@pytest.fixture(scope="module")
def thesis_run():
    scenario = load_scenario("thesis_ch3", ["duration=1"])
    return scenario, simulate(scenario).logs


def test_the_log_holds_s_ref_and_the_tips_arc_length_s(thesis_run):
    scenario, logs = thesis_run
    assert {"s", "s_ref"} <= logs.keys() and "y_ref" not in logs
    # On the thesis wall (x = 0.5 m, tangent +y) s is the tip's y: here from the joint
    # angles by the arm's forward kinematics, written out.
    (q1, q2), arm = logs["q"].T, scenario.arm
    y = arm.l1 * np.sin(q1) + arm.l2 * np.sin(q1 + q2)
    np.testing.assert_allclose(logs["s"], y, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(logs["e_s"], logs["s_ref"] - logs["s"])
    assert logs["s_ref"][0] == pytest.approx(scenario.start.tip[1])  # the move starts there


def _write_former_log(path, logs):
    """log.npz as written before s was logged: s_ref named y_ref, no s."""
    former = {("y_ref" if name == "s_ref" else name): v for name, v in logs.items() if name != "s"}
    entries = [
        {**asdict(SIGNALS["s_ref"]), "name": "y_ref"} if n == "y_ref" else asdict(SIGNALS[n])
        for n in former
    ]
    np.savez(path, **former, **{SCHEMA_KEY: np.array(json.dumps(entries))})


def test_a_former_log_is_read_in_todays_names(thesis_run, tmp_path):
    _, logs = thesis_run
    _write_former_log(tmp_path / "log.npz", logs)
    back = read_log(tmp_path / "log.npz")
    assert back.keys() - {"s"} == logs.keys() - {"s"} and "s" in back
    np.testing.assert_array_equal(back["s_ref"], logs["s_ref"])  # the former y_ref
    np.testing.assert_allclose(back["s"], logs["s"], rtol=0, atol=1e-15)  # s_ref − e_s
    for name in logs.keys() - {"s"}:
        np.testing.assert_array_equal(back[name], logs[name])


def test_a_former_run_folder_is_exported_in_todays_names(thesis_run, tmp_path):
    _, logs = thesis_run
    _write_former_log(tmp_path / "log.npz", logs)
    assert main(["export", str(tmp_path), "--format", "csv"]) == 0
    header = (tmp_path / "log.csv").read_text().splitlines()[0].split(",")
    assert "s_ref [m]" in header and "s [m]" in header and "y_ref [m]" not in header
