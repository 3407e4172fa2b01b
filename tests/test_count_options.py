"""The study commands' counts (--workers, --dask-local, --budget) below 1 are refused
before any work, in one line naming the option and the value as given, as a scenario's
fields are (`--workers = 0: must be >= 1`; issue 16, class 4)."""

from pathlib import Path

import pytest

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.studies import tuning
from contour_tracking.diagrams.studies.benchmark import CONTROLLER_FILE

ROOT = Path(__file__).resolve().parents[1]
PLAN = {  # the study's file, where it has one
    "sweep": "scenario: thesis_ch3\ngrid: {duration: [0.01]}\n",
    "ablate": "scenario: thesis_ch3\nvariants: {a: []}\n",
}
OTHER_ARGUMENTS = {
    "benchmark": [str(ROOT / "benchmarks" / "suites" / "default.yaml")],
    "study-claims": ["--calibration", str(ROOT / "docs" / "calibration.json")],
}
CASES = [
    ("sweep", "--dask-local", "0"),
    ("sweep", "--dask-local", "-3"),
    ("sweep", "--workers", "0"),
    ("ablate", "--dask-local", "0"),
    ("ablate", "--workers", "-1"),
    ("study-derivative", "--workers", "0"),
    ("calibrate", "--dask-local", "0"),
    ("study-claims", "--workers", "0"),
    ("benchmark", "--workers", "0"),
    ("tune", "--workers", "0"),
    ("tune", "--budget", "0"),
    ("tune", "--budget", "-2"),
    ("reproduce", "--workers", "0"),
    ("reproduce", "--workers", "-2"),
]


@pytest.mark.parametrize("command, option, value", CASES, ids=lambda v: v)
def test_a_count_below_one_is_refused_in_one_line_before_any_work(
    tmp_path, monkeypatch, capsys, command, option, value
):
    def never(*args):  # the shipped diagrams/controllers.yaml is never rewritten here
        raise AssertionError(f"wrote {args[0]}")

    monkeypatch.setattr(tuning, "atomic_write_text", never)
    before = CONTROLLER_FILE.read_bytes()
    given = list(OTHER_ARGUMENTS.get(command, []))
    if command in PLAN:
        plan = tmp_path / "plan.yaml"
        plan.write_text(PLAN[command])
        given.append(str(plan))
    out = tmp_path / "out"
    assert main([command, *given, "--out", str(out), option, value]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == f"error: {option} = {value}: must be >= 1\n"
    assert not out.exists()
    assert CONTROLLER_FILE.read_bytes() == before
