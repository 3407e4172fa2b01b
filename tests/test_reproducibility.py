"""Reruns give identical logs; a run folder holds what is needed to regenerate it; Ctrl-C
keeps what was simulated."""

import json
import os
import shutil
import signal
import threading

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import EXIT_INTERRUPTED
from contour_tracking.diagrams.scenario import load_scenario, scenario_from_yaml, scenario_to_yaml
from contour_tracking.diagrams.studies.figures import regenerate
from contour_tracking.diagrams.studies.runner import simulate_scenarios

SHORT = ["duration=2.0"]


def test_rerun_in_series_and_in_a_worker_process_is_bit_identical():
    first = simulate(load_scenario("thesis_ch4", SHORT)).logs
    second = simulate(load_scenario("thesis_ch4", SHORT)).logs
    (in_worker,) = simulate_scenarios([("thesis_ch4", SHORT)], workers=2)  # a process
    in_worker = in_worker.logs
    for key in first:
        np.testing.assert_array_equal(second[key], first[key], err_msg=key)
        np.testing.assert_array_equal(in_worker[key], first[key], err_msg=key)


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "ch4"
    assert main(["run", "thesis_ch4", "--set", "duration=1.5", "--out", str(out)]) == 0
    return out


def test_folder_holds_the_exact_scenario_and_the_versions(run_folder):
    saved = scenario_from_yaml((run_folder / "scenario.yaml").read_text())
    assert scenario_to_yaml(saved) == scenario_to_yaml(
        load_scenario("thesis_ch4", ["duration=1.5"])
    )
    provenance = json.loads((run_folder / "metrics.json").read_text())["provenance"]
    assert provenance["drake_version"].startswith("1.")
    assert provenance["project_version"]
    assert "git_commit" in provenance  # None outside a git checkout


def test_figures_regenerate_from_the_folder_alone(run_folder, tmp_path):
    copy = shutil.copytree(run_folder, tmp_path / "copy")
    for png in copy.glob("*.png"):
        png.unlink()
    written = regenerate(copy)
    assert {p.name for p in written} == {p.name for p in run_folder.glob("*.png")}
    assert all(p.stat().st_size > 0 for p in written)


def test_ctrl_c_during_a_run_keeps_the_logs_and_marks_them_incomplete(tmp_path, capsys):
    # SIGINT half a second into a 30 s run (≈ 3 s of work): Python raises
    # KeyboardInterrupt inside the next system callback.
    timer = threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    try:
        code = main(
            ["run", "thesis_ch3", "--set", "duration=30", "--no-figures", "--out", str(tmp_path)]
        )
    finally:
        timer.cancel()
    assert code == EXIT_INTERRUPTED
    assert "stopped: interrupted at t = " in capsys.readouterr().err
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["interrupted"] is True
    with np.load(tmp_path / "log.npz") as log:
        assert 0.0 < log["t"][-1] < 30.0
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind
