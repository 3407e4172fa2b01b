"""The example plug-in package (examples/contour_plugin_example), installed as a user
installs theirs, through `run`, a two-controller `benchmark` and `tune`: its controller
and its contour are found by their tags and registry names through the entry-point
group alone, in the CLI and in the worker processes."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "contour_plugin_example"
CONTOUR = [sys.executable, "-m", "contour_tracking.diagrams.cli"]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The example installed (not editable) into a folder of its own, on PYTHONPATH:
    its entry point is then what an installed package's is, and the venv is untouched."""
    target = tmp_path_factory.mktemp("site")
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target)]
        + [str(EXAMPLE)],
        check=True,
        capture_output=True,
    )
    return {**os.environ, "PYTHONPATH": str(target)}


def contour(env, *args, cwd):
    return subprocess.run(
        [*CONTOUR, *args], env=env, cwd=cwd, capture_output=True, text=True, timeout=600
    )


def test_run_names_the_plugin_in_its_folder(installed, tmp_path):
    done = contour(
        installed,
        "run",
        str(EXAMPLE / "bump_wall.yaml"),
        "--out",
        "run",
        "--no-figures",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    scenario = (tmp_path / "run" / "scenario.yaml").read_text()
    assert "controller: !ForcePITangentPDParameters" in scenario
    assert "contour: !BumpWall" in scenario
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["controller"]["name"] == "force_pi_tangent_pd"
    assert metrics["controller"]["source"] == (
        "contour_plugin_example.force_pi:ForcePITangentPDParameters"
    )
    assert metrics["status"] == "ok"  # it keeps contact over the bump
    # Without the plug-in the tag is unknown, in one line.
    plain = {k: v for k, v in installed.items() if k != "PYTHONPATH"}
    refused = contour(plain, "run", str(EXAMPLE / "bump_wall.yaml"), "--out", "x", cwd=tmp_path)
    assert refused.returncode == 2
    assert "unknown choice !BumpWall" in refused.stderr and "\n" not in refused.stderr.strip()


def test_a_benchmark_with_the_plugin_controller(installed, tmp_path):
    done = contour(
        installed,
        "benchmark",
        str(EXAMPLE / "suite.yaml"),
        "--out",
        "bench",
        "--workers",
        "2",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "bench" / "results.csv") as table:
        rows = list(csv.DictReader(table))
    ran = {(row["case"], row["controller"]): row["status"] for row in rows}
    assert ran == {
        (case, controller): "ok"
        for case in ("line", "bump")
        for controller in ("force_pi_tangent_pd", "parallel")
    }
    assert "force_pi_tangent_pd" in (tmp_path / "bench" / "leaderboard.md").read_text()


def test_tune_takes_the_plugin_over_its_declared_gains(installed, tmp_path):
    done = contour(installed, "tune", "--budget", "2", "--out", "tuning", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    tuned = (tmp_path / "tuning" / "controllers.yaml").read_text()
    entry = tuned.split("  force_pi_tangent_pd:")[1]  # the last entry: the plug-in's
    assert '"controller=!ForcePITangentPDParameters {}"' in entry
    for gain in ("k_P", "k_I", "b_n", "k_s", "b_t"):
        assert f"controller.{gain}=" in entry, gain
    # Nothing was written inside the package.
    assert "force_pi_tangent_pd" not in (ROOT / "diagrams" / "controllers.yaml").read_text()
