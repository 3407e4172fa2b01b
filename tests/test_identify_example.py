"""The shipped identification example (docs/howto/identify.md): identification/example's
CSV is what its script writes, the how-to's command on it gives the committed
docs/identify_example/identify.md's estimates, and the committed identified.yaml runs.

The how-to's command also fits v_s by output error, about 8 minutes on this project's
2-core machine; the test runs it without v_s (a few seconds). The equation-error
estimates do not depend on it: they are solved first, with v_s at the scenario's value
(docs/model.md §20.5), so their rows must match the committed ones digit for digit.
"""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.identification import FIELDS, PARAMETERS
from contour_tracking.diagrams.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "identification" / "example"
SHIPPED = ROOT / "docs" / "identify_example"
ROW = re.compile(r"^\| (\w+) \| (\S+) \| (\[[^]]+\]) \|", re.M)


def _estimates(path: Path) -> dict[str, tuple[str, str]]:
    """identify.md's table: parameter → (estimate, 95 % interval), as printed."""
    return {name: (value, interval) for name, value, interval in ROW.findall(path.read_text())}


def test_the_example_csv_is_what_its_script_writes(tmp_path):
    csv = tmp_path / "arm_log.csv"
    script = EXAMPLE / "make_csv.py"
    subprocess.run([sys.executable, str(script), str(csv)], check=True, cwd=ROOT)
    assert csv.read_bytes() == (EXAMPLE / "arm_log.csv").read_bytes()


def test_the_howto_command_gives_the_shipped_estimates(tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    shipped = _estimates(SHIPPED / "identify.md")
    assert set(shipped) == set(PARAMETERS) | {"v_s"}
    command = [
        "identify",
        "identification/example/arm_log.csv",
        "--columns",
        "identification/example/columns.yaml",
        "--scenario",
        "identification/excitation.yaml",
        "--fit",
        ",".join(PARAMETERS),
        "--out",
        str(tmp_path),
    ]
    assert main(command) == 0
    rerun = _estimates(tmp_path / "identify.md")
    assert rerun == {name: shipped[name] for name in PARAMETERS}


def test_the_shipped_identified_yaml_holds_the_estimates_and_runs(tmp_path):
    identified = load_scenario(str(SHIPPED / "identified.yaml"))
    for name, (value, _) in _estimates(SHIPPED / "identify.md").items():
        part, leaf = FIELDS[name][0].split(".")
        assert getattr(getattr(identified, part), leaf) == pytest.approx(float(value), rel=1e-5)
    out = tmp_path / "run"
    yaml = str(SHIPPED / "identified.yaml")
    short = ["--set", "controller.free_time=2.0", "--set", "duration=5.0"]  # 1 s pressing
    assert main(["run", yaml, *short, "--no-figures", "--out", str(out)]) == 0
    assert json.loads((out / "metrics.json").read_text())["status"] == "ok"
