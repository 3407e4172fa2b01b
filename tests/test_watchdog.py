"""A run that crawls stops (exit 3, logs kept, the stiff field named); a run that ends
at its first step keeps its logs and exits 3; --no-figures skips the replay too."""

import json

import numpy as np
from pydrake.systems.analysis import Simulator

from contour_tracking.diagrams import build
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.outputs import EXIT_DIVERGED
from contour_tracking.diagrams.scenario import load_scenario


def test_a_run_below_the_progress_floor_stops_with_its_logs_and_names_the_stiff_field(
    tmp_path, capsys, monkeypatch
):
    # The floor raised far above what any run reaches, the time and interval shortened.
    monkeypatch.setattr(build, "WATCH_FLOOR", 1e6)
    monkeypatch.setattr(build, "WATCH_TIME", 0.4)
    monkeypatch.setattr(build, "WATCH_INTERVAL", 0.1)
    out = tmp_path / "run"
    # A run long enough to outlast WATCH_TIME on the fastest machine (60 s simulated
    # takes seconds), so the watchdog, not the run's end, decides.
    args = ["thesis_ch3", "--set", "duration=60", "--no-figures", "--out", str(out)]
    code = main(["run", *args])
    err = capsys.readouterr().err
    assert code == EXIT_DIVERGED, err
    assert "simulation too slow at t = " in err and "below the floor of 1e+06" in err
    assert "the stiffest field is friction.Fc2 = 0.2" in err  # the elbow's Coulomb slope
    logs = read_log(out / "log.npz")
    assert 0 < logs["t"][-1] < 60.0  # stopped early, what it simulated kept
    assert json.loads((out / "metrics.json").read_text())["complete"] is False


def test_the_watchdog_leaves_no_timer_or_handler_behind():
    import signal

    before = signal.getsignal(signal.SIGALRM)
    scenario = load_scenario("thesis_ch3", ["duration=0.1"])
    build.simulate(scenario)
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)
    assert signal.getsignal(signal.SIGALRM) is before


class _FailsAtOnce(Simulator):
    def AdvanceTo(self, boundary_time, interruptible=True):
        raise RuntimeError("the integrator gave up at its first step")


def test_a_run_that_diverges_at_its_first_step_keeps_its_logs_and_exits_3(
    tmp_path, capsys, monkeypatch
):
    monkeypatch.setattr(build, "Simulator", _FailsAtOnce)
    out = tmp_path / "run"
    code = main(["run", "thesis_ch3", "--out", str(out)])  # figures on: none to draw
    err = capsys.readouterr().err
    assert code == EXIT_DIVERGED, err
    assert "Traceback" not in err and "gave up at its first step" in err
    assert read_log(out / "log.npz")["t"].size == 0
    assert not (out / "replay.html").exists()


def test_no_figures_skips_the_replay_too(tmp_path):
    out = tmp_path / "run"
    assert (
        main(["run", "thesis_ch3", "--set", "duration=0.2", "--no-figures", "--out", str(out)])
        == 0
    )
    names = {p.name for p in out.iterdir()}
    assert "replay.html" not in names and not any(n.endswith(".png") for n in names)
    assert np.all(np.isfinite(read_log(out / "log.npz")["F_N"]))
