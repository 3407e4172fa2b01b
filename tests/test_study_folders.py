"""A study's run folders are written as `contour run` writes its own (RunFolder,
outputs.write_run_folder): a benchmark's runs/<case>/<controller>/, an ablation's
variant, a reproduction's thesis_ch3/. A repeated run replaces the folder whole, and a
worker stopped or killed while writing leaves the previous run as it was (issue 16,
class 1)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from contour_tracking.diagrams import outputs
from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.outputs import RunFolder, read_metrics, verify_run_folder, write_run
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import reproduce
from contour_tracking.diagrams.studies.ablation import run_variant
from contour_tracking.diagrams.studies.benchmark import run_case

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["duration=0.3"]


def previous_run(folder: Path) -> dict[str, bytes]:
    """A whole run in `folder` with a figure of its own (listed in its metrics.json),
    and a file that is not a run's; returns the folder's files."""
    scenario = load_scenario("thesis_ch3", ["duration=0.2"])
    with RunFolder(folder) as staging:
        (staging / "fig_old.png").write_bytes(b"the previous run's figure")
        write_run(simulate(scenario), scenario, staging)
    (folder / "notes.txt").write_text("mine")
    assert verify_run_folder(folder) == []
    return files(folder)


def files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def beside(folder: Path) -> list[str]:
    """RunFolder's hidden entries beside `folder`: a staging folder, a lock."""
    return sorted(p.name for p in folder.parent.iterdir() if p.name.startswith("."))


@pytest.mark.parametrize("worker", [run_case, run_variant], ids=["benchmark", "ablation"])
def test_a_repeated_study_run_replaces_its_folder_whole(tmp_path, worker):
    folder = tmp_path / "runs" / "line" / "hybrid_constant"
    previous_run(folder)
    worker(load_scenario("thesis_ch3", SHORT), str(folder))
    assert "fig_old.png" not in files(folder), "the previous run's figure is still there"
    assert (folder / "notes.txt").read_text() == "mine"  # not a run's file: kept
    assert verify_run_folder(folder) == [] and read_metrics(folder)["complete"] is True
    assert beside(folder) == []


@pytest.mark.parametrize("worker", [run_case, run_variant], ids=["benchmark", "ablation"])
def test_a_study_run_stopped_while_writing_leaves_the_previous_run(tmp_path, monkeypatch, worker):
    folder = tmp_path / "variant"
    before = previous_run(folder)

    def stopped(*args):  # after log.npz, before scenario.yaml and metrics.json
        raise KeyboardInterrupt

    monkeypatch.setattr(outputs, "scenario_to_yaml", stopped)
    with pytest.raises(KeyboardInterrupt):
        worker(load_scenario("thesis_ch3", SHORT), str(folder))
    assert files(folder) == before and verify_run_folder(folder) == []
    assert beside(folder) == []


KILLED = """
import os, signal, sys
from contour_tracking.diagrams import outputs
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.benchmark import run_case

outputs.scenario_to_yaml = lambda scenario: os.kill(os.getpid(), signal.SIGKILL)
run_case(load_scenario("thesis_ch3", ["duration=0.3"]), sys.argv[1])
"""


def test_a_benchmark_worker_killed_while_writing_leaves_the_previous_run(tmp_path):
    folder = tmp_path / "runs" / "line" / "hybrid_constant"
    before = previous_run(folder)
    done = subprocess.run(
        [sys.executable, "-c", KILLED, str(folder)], cwd=ROOT, capture_output=True, text=True
    )
    assert done.returncode == -9, done.stderr
    assert files(folder) == before and verify_run_folder(folder) == []
    assert any(".partial-" in name for name in beside(folder))  # the killed one's, hidden
    run_case(load_scenario("thesis_ch3", SHORT), str(folder))  # the study's rerun
    assert verify_run_folder(folder) == [] and "fig_old.png" not in files(folder)
    assert beside(folder) == []  # its staging folder removed


def test_a_reproduction_stopped_while_writing_a_folder_leaves_it_whole(tmp_path, monkeypatch):
    def short_runs(specs, workers):
        return [simulate(load_scenario(name, [*overrides, *SHORT])) for name, overrides in specs]

    monkeypatch.setattr(reproduce, "simulate_scenarios", short_runs)
    folder = tmp_path / "thesis_ch3"
    before = previous_run(folder)

    def stopped(*args):  # after the logs and the diagram, before metrics.json
        raise KeyboardInterrupt

    with monkeypatch.context() as patched:
        patched.setattr(reproduce, "write_replay", stopped)
        with pytest.raises(KeyboardInterrupt):
            reproduce._runs(tmp_path, workers=1)
    assert files(folder) == before and verify_run_folder(folder) == []
    reproduce._runs(tmp_path, workers=1)
    for name in ("thesis_ch3", "thesis_ch4", "thesis_ch4_velocity_error"):
        assert verify_run_folder(tmp_path / name) == [], name
    assert "fig_old.png" not in files(folder) and (folder / "replay.html").is_file()
    assert not [n for n in os.listdir(tmp_path) if n.startswith(".")]
