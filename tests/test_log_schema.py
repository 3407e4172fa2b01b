"""The log schema (diagrams/log_schema.py): the logs a run returns are the schema's
signals with the schema's columns, bad logs are refused by name, and the README's table
is the schema."""

import json
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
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

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture(scope="module")
def fuzzy_logs():
    overrides = [
        "duration=0.2",
        "controller.frame=!EstimatedFrame {}",
        "loop.velocity_cutoff=100",  # the measured state's signals
    ]
    return simulate(load_scenario("thesis_ch4", overrides)).logs


def test_a_fuzzy_run_logs_every_signal_of_the_schema(fuzzy_logs):
    # The hybrid controller with the fuzzy tuner and an estimated frame has every
    # optional port; the loop's velocity estimate adds the measured state.
    assert set(fuzzy_logs) == set(SIGNALS)
    rows = fuzzy_logs["t"].size
    for signal in LOG_SIGNALS:
        values = fuzzy_logs[signal.name]
        assert values.shape == ((rows, len(signal.columns)) if signal.columns else (rows,))


def test_constant_gains_log_no_chattering_of_a_tuner():
    logs = simulate(load_scenario("thesis_ch3", ["duration=0.1"])).logs
    assert "gamma" not in logs and np.all(logs["k_F"] == 1.5)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda logs: logs.update(wrench=np.zeros(3)), "'wrench' is not in the log schema"),
        (lambda logs: logs.update(tau=np.zeros((3, 3))), "'tau' has 3 columns, the schema 2"),
        (lambda logs: logs.pop("F_N"), "logs lack F_N"),
    ],
)
def test_logs_off_the_schema_are_refused(fuzzy_logs, change, message):
    logs = dict(fuzzy_logs)
    change(logs)
    with pytest.raises(ValueError, match=message):
        check_logs(logs)


def test_the_readme_table_is_the_schema():
    text = README.read_text()
    table = text.split("<!-- log schema -->\n")[1].split("<!-- /log schema -->")[0]
    assert table == markdown_table()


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
