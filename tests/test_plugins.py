"""Plug-ins named with --plugin or a plugins: list (diagrams/plugins.py): loaded before
the scenario is read, recorded in the run folder so that it rebuilds, sent to a Dask
cluster's workers, and refused in one line when they do not load."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

CONTOUR = [sys.executable, "-m", "contour_tracking.diagrams.cli"]
PLUGIN = """
from dataclasses import dataclass

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.registry import Choice


@dataclass
class HoldStillParameters:
    torque: float = 0.0  # N·m on both joints
    period: float = 0.002  # s


class HoldStill(LeafSystem):
    def __init__(self, scenario):
        super().__init__()
        self.DeclareVectorInputPort("arm_state", 4)
        torque = scenario.controller.torque
        index = self.DeclareDiscreteState([torque, torque])
        self.DeclareStateOutputPort("joint_torque_command", index)
        self.DeclarePeriodicDiscreteUpdateEvent(
            scenario.controller.period, 0.0, lambda context, state: None
        )


CONTROLLERS.register(Choice("hold_still", HoldStillParameters, HoldStill))
"""
CHOOSE = ["--set", "controller=!HoldStillParameters {torque: 0.5}"]
CHOOSE += ["--set", "feedforward=!NoFeedforward {}", "--set", "duration=0.2"]


def contour(*args, cwd: Path):
    return subprocess.run([*CONTOUR, *args], cwd=cwd, capture_output=True, text=True, timeout=300)


def test_a_file_plugin_runs_and_its_folder_rebuilds_it(tmp_path):
    (tmp_path / "hold_still.py").write_text(PLUGIN)
    done = contour(
        "run",
        "thesis_ch3",
        *CHOOSE,
        "--plugin",
        "hold_still.py",
        "--out",
        "a",
        "--no-figures",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    scenario = (tmp_path / "a" / "scenario.yaml").read_text()
    assert "!HoldStillParameters" in scenario
    assert str(tmp_path / "hold_still.py") in scenario  # plugins: the file, absolute
    # The folder's scenario.yaml alone, from elsewhere, loads the plug-in and reruns it.
    again = contour(
        "run",
        str(tmp_path / "a" / "scenario.yaml"),
        "--out",
        str(tmp_path / "b"),
        "--no-figures",
        cwd=tmp_path.parent,
    )
    assert again.returncode == 0, again.stderr
    logs = [np.load(tmp_path / f / "log.npz")["tau_cmd"] for f in ("a", "b")]
    assert np.array_equal(logs[0], logs[1]) and np.all(logs[0][1:] == 0.5)


def test_a_plugin_that_does_not_load_is_one_line(tmp_path):
    (tmp_path / "broken.py").write_text("raise RuntimeError('no licence server')\n")
    for plugin, expected in (
        (
            "broken.py",
            "plugin '" + str(tmp_path / "broken.py") + "': cannot be loaded "
            "(RuntimeError: no licence server)",
        ),
        (
            "not_a_module_here",
            "plugin 'not_a_module_here': cannot be loaded "
            "(ModuleNotFoundError: No module named 'not_a_module_here')",
        ),
    ):
        done = contour("run", "thesis_ch3", "--plugin", plugin, "--out", "x", cwd=tmp_path)
        assert done.returncode == 2
        assert done.stderr.strip() == f"error: {expected}"


def test_a_dask_cluster_is_sent_the_plugin(tmp_path):
    pytest.importorskip("distributed")
    (tmp_path / "hold_still.py").write_text(PLUGIN)
    (tmp_path / "sweep.yaml").write_text(
        "scenario: thesis_ch3\n"
        'common: ["controller=!HoldStillParameters {}", "feedforward=!NoFeedforward {}"]\n'
        "grid: {duration: [0.1, 0.2], controller.torque: [0.0, 1.0]}\n"
    )
    done = contour(
        "sweep",
        "sweep.yaml",
        "--plugin",
        "hold_still.py",
        "--out",
        "out",
        "--dask-local",
        "2",
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "Dask at" in done.stdout and "4 never_touched" in done.stdout, done.stdout
