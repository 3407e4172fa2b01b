"""A run's folder holds one run whole (diagrams/outputs.py RunFolder, finish_run,
verify_run_folder): a second run replaces it whole, a failed one leaves it as it was, two
writers at once are refused, and metrics.json lists the run's files (issue 16, class 1)."""

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams import outputs
from contour_tracking.diagrams.build import SimulationInterrupted, build_diagram, simulate
from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.outputs import (
    OutputError,
    RunFolder,
    check_out_dir,
    finish_run,
    read_metrics,
    verify_run_folder,
    write_diagram_picture,
    write_run,
    write_run_logs,
)
from contour_tracking.diagrams.replay import write_replay
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import figures


def contour_run(out: Path, duration: float, with_figures=True, overwrite=True) -> dict:
    """What `contour run thesis_ch3 --set duration=... --out OUT` does with RunFolder:
    logs and scenario first, then the diagram, replay and figures, metrics.json last."""
    scenario = load_scenario("thesis_ch3", [f"duration={duration}"])
    built = build_diagram(scenario)
    folder = RunFolder(out, overwrite=overwrite)
    with folder as staging:
        try:
            result = simulate(scenario, built)
        except SimulationInterrupted as interrupted:
            write_run(interrupted.result, scenario, staging)
            folder.keep_incomplete()
            raise
        metrics = write_run_logs(result, scenario, staging)
        write_diagram_picture(built.diagram, staging, built.layout)
        write_replay(result.logs, scenario, staging / "replay.html")
        if with_figures:
            figures.write_run_figures(result.logs, scenario, staging)
        return finish_run(staging, metrics)


def contents(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


def leftovers(out: Path) -> list[str]:
    """Anything of RunFolder's beside `out`: a staging or old folder, the lock."""
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


@pytest.fixture(scope="module")
def first(tmp_path_factory):
    """A 0.5 s run with figures, the folder's bytes kept to compare with."""
    out = tmp_path_factory.mktemp("first") / "run"
    contour_run(out, 0.5)
    return out, contents(out)


def fresh_copy(first, tmp_path) -> Path:
    out = tmp_path / "run"
    out.mkdir()
    for name, data in first[1].items():
        (out / name).write_bytes(data)
    return out


def test_a_run_folder_lists_its_files_and_verifies_clean(first):
    out, files = first
    metrics = json.loads(files["metrics.json"])
    assert metrics["complete"] is True
    assert set(metrics["files"]) == set(files) - {"metrics.json"}
    assert {"log.npz", "scenario.yaml", "replay.html", "diagram.dot"} <= set(metrics["files"])
    assert any(n.startswith("fig_") for n in metrics["files"])
    assert verify_run_folder(out) == []
    assert leftovers(out) == []
    assert out.stat().st_mode & 0o777 == 0o777 & ~outputs._UMASK  # not mkdtemp's 0700


def test_a_second_run_into_the_folder_leaves_none_of_the_firsts_files(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    metrics = contour_run(out, 0.3, with_figures=False)
    names = {p.name for p in out.iterdir()}
    assert not [n for n in names if n.startswith("fig_")]  # the first run's figures: gone
    assert names == set(metrics["files"]) | {"metrics.json"}
    assert read_log(out / "log.npz")["t"][-1] == pytest.approx(0.3)
    assert read_metrics(out)["simulated_time"] == pytest.approx(0.3)
    assert "duration: 0.3" in (out / "scenario.yaml").read_text()
    assert verify_run_folder(out) == []
    assert leftovers(out) == []


def test_the_swap_without_renameat2_gives_the_same_folder(first, tmp_path, monkeypatch):
    monkeypatch.setattr(outputs, "_exchange", lambda a, b: False)  # rename aside, then in
    out = fresh_copy(first, tmp_path)
    contour_run(out, 0.3, with_figures=False)
    assert not list(out.glob("fig_*")) and verify_run_folder(out) == []
    assert leftovers(out) == []


@pytest.mark.parametrize("error", [RuntimeError("a figure failed"), KeyboardInterrupt()])
def test_a_run_whose_figures_fail_leaves_the_previous_folder_untouched(
    first, tmp_path, monkeypatch, error
):
    out = fresh_copy(first, tmp_path)
    before = contents(out)
    drawn = figures.run_figures

    def failing(logs, scenario):
        def fail():
            raise error

        return [drawn(logs, scenario)[0], ("fig_9.9_failing", fail)]  # one written first

    monkeypatch.setattr(figures, "run_figures", failing)
    with pytest.raises(type(error)):
        contour_run(out, 0.3)
    assert contents(out) == before
    assert verify_run_folder(out) == []
    assert leftovers(out) == []  # the staging folder removed, the lock released


def test_an_interrupted_run_is_promoted_with_complete_false(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    scenario = load_scenario("thesis_ch3", ["duration=0.3"])
    result = simulate(scenario)
    folder = RunFolder(out, overwrite=True)
    with pytest.raises(KeyboardInterrupt), folder as staging:
        write_run_logs(result, scenario, staging)  # the log, not yet metrics.json
        folder.keep_incomplete()
        raise KeyboardInterrupt
    metrics = read_metrics(out)
    assert metrics["complete"] is False and metrics["interrupted"] is True
    assert set(metrics["files"]) == {"log.npz", "scenario.yaml"}
    assert not list(out.glob("fig_*")) and not (out / "replay.html").exists()
    assert read_log(out / "log.npz")["t"][-1] == pytest.approx(0.3)
    assert verify_run_folder(out) == []
    assert leftovers(out) == []


def test_an_interrupted_simulation_keeps_its_metrics(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    scenario = load_scenario("thesis_ch3", ["duration=0.3"])
    full = simulate(scenario)
    cut = {k: v[:50] for k, v in full.logs.items()}
    interrupted = replace(full, logs=cut, interrupted=True)
    folder = RunFolder(out, overwrite=True)
    with pytest.raises(SimulationInterrupted), folder as staging:
        write_run(interrupted, scenario, staging)  # as run_scenario does on Ctrl-C
        folder.keep_incomplete()
        raise SimulationInterrupted(interrupted)
    metrics = read_metrics(out)
    assert metrics["complete"] is False and metrics["interrupted"] is True
    assert metrics["simulated_time"] == pytest.approx(cut["t"][-1])
    assert "row" in metrics and verify_run_folder(out) == []


def test_a_second_writer_is_refused_in_one_line(tmp_path):
    out = tmp_path / "run"
    with RunFolder(out) as staging:
        (staging / "log.npz").write_text("the first writer's")
        with pytest.raises(OutputError) as refused:
            RunFolder(out, overwrite=True).__enter__()
        message = str(refused.value)
        assert "\n" not in message and message.startswith(f"{out}: another run is writing")
        assert f"process {os.getpid()}" in message
        finish_run(staging, {"complete": True})
    assert (out / "log.npz").read_text() == "the first writer's"  # the refused one: no harm
    with RunFolder(out, overwrite=True) as staging:  # released: the next run may write
        finish_run(staging, {"complete": True})
    assert not (out / "log.npz").exists() and leftovers(out) == []


def test_a_lock_held_by_another_process_refuses(tmp_path):
    out = tmp_path / "run"
    lock = tmp_path / ".run.lock"
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import fcntl, sys\n"
            f"f = open({str(lock)!r}, 'w')\n"
            "fcntl.flock(f, fcntl.LOCK_EX)\n"
            "print('held', flush=True)\n"
            "sys.stdin.read()\n",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline() == "held\n"
        with pytest.raises(OutputError, match=r"another run is writing this folder"):
            RunFolder(out).__enter__()
    finally:
        holder.stdin.close()
        holder.wait(timeout=30)
    assert not out.exists()


def test_a_tampered_missing_or_extra_file_is_reported(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    assert verify_run_folder(out) == []
    (out / "notes.txt").write_text("mine")  # not a run's file: --overwrite keeps it
    assert verify_run_folder(out) == []
    with open(out / "log.npz", "ab") as f:
        f.write(b"\0")
    (out / "scenario.yaml").unlink()
    (out / "fig_3.2.9_other_run.png").write_bytes(b"another run's")
    (out / ".log.npz.x1y2.npz").write_bytes(b"a killed writer's")
    problems = verify_run_folder(out)
    assert len(problems) == 4, problems
    assert [p.split(":")[0] for p in problems] == [
        "log.npz",
        "scenario.yaml",
        ".log.npz.x1y2.npz",
        "fig_3.2.9_other_run.png",
    ]
    assert "sha256 differs" in problems[0] and "missing" in problems[1]
    assert all("not listed" in p for p in problems[2:])


def test_an_export_older_than_the_log_is_reported(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    (out / "log.csv").write_text("t\n0\n")  # written after the run: fine
    assert verify_run_folder(out) == []
    log = (out / "log.npz").stat().st_mtime
    os.utime(out / "log.csv", (log - 10, log - 10))
    assert verify_run_folder(out) == [
        "log.csv: older than log.npz, an export of another run's log"
    ]


def test_a_folder_without_a_manifest_is_reported(tmp_path):
    assert verify_run_folder(tmp_path) == ["metrics.json: missing, not a finished run's folder"]
    (tmp_path / "metrics.json").write_text('{"complete": true}')
    assert "no file list" in verify_run_folder(tmp_path)[0]


def test_redrawing_the_figures_in_a_copy_keeps_the_folder_whole(first, tmp_path):
    """What `contour figures FOLDER` does: copy the run's files aside, redraw, finish."""
    out = tmp_path / "run"
    contour_run(out, 0.3, with_figures=False)
    log = (out / "log.npz").read_bytes()
    with RunFolder(out, overwrite=True, copy_existing=True) as staging:
        written = figures.regenerate(staging, fmt="svg")
        finish_run(staging, read_metrics(staging))
    assert written and all((out / p.name).is_file() for p in written)
    assert (out / "log.npz").read_bytes() == log
    assert verify_run_folder(out) == [] and read_metrics(out)["complete"] is True


def test_overwrite_keeps_what_is_not_a_runs_and_refuses_without_it(first, tmp_path):
    out = fresh_copy(first, tmp_path)
    (out / "notes.txt").write_text("mine")
    (out / "mine").mkdir()
    (out / "mine" / "data.txt").write_text("mine too")
    with pytest.raises(OutputError) as refused:
        contour_run(out, 0.3, with_figures=False, overwrite=False)
    assert str(refused.value).startswith(f"{out}: not empty (diagram.dot, ")
    assert "--overwrite" in str(refused.value)
    contour_run(out, 0.3, with_figures=False)
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "mine" / "data.txt").read_text() == "mine too"
    assert not list(out.glob("fig_*")) and verify_run_folder(out) == []


def test_a_failed_swap_puts_everything_back(first, tmp_path, monkeypatch):
    out = fresh_copy(first, tmp_path)
    (out / "notes.txt").write_text("mine")
    before = contents(out)

    def broken(a, b):
        raise OSError(5, "Input/output error")

    monkeypatch.setattr(outputs, "_exchange", broken)
    with pytest.raises(OSError, match="Input/output error"):
        contour_run(out, 0.3, with_figures=False)
    assert contents(out) == before and leftovers(out) == []


def test_out_checks(tmp_path, monkeypatch):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(OutputError, match=r"is a file, not a folder"):
        check_out_dir(a_file)
    with pytest.raises(OutputError, match=rf"^{tmp_path / 'a_file' / 'run'}: cannot make"):
        RunFolder(a_file / "run").__enter__()
    check_out_dir(tmp_path / "missing")  # made by the run
    (tmp_path / "here").mkdir()
    (tmp_path / "here" / "x.txt").write_text("")
    monkeypatch.chdir(tmp_path / "here")
    with pytest.raises(OutputError, match=r"^\.: is the current folder"):
        RunFolder(Path("."), overwrite=True).__enter__()
    assert leftovers(tmp_path / "here") == []


def test_a_killed_writers_staging_folder_is_removed_by_the_next(tmp_path):
    out = tmp_path / "run"
    stale = tmp_path / ".run.partial-99999-abcd_123"
    stale.mkdir()
    other = tmp_path / ".run2.partial-99999-abcd_123"  # another folder's: not ours
    other.mkdir()
    with RunFolder(out) as staging:
        finish_run(staging, {"complete": True})
    assert not stale.exists() and other.exists()


def test_a_symlinked_out_stays_a_link(tmp_path):
    target = tmp_path / "real"
    target.mkdir()
    link = tmp_path / "link"
    link.symlink_to(target)
    with RunFolder(link) as staging:
        (staging / "log.npz").write_bytes(b"x")
        finish_run(staging, {"complete": True})
    assert link.is_symlink() and (target / "log.npz").read_bytes() == b"x"
    assert np.array_equal(sorted(p.name for p in target.iterdir()), ["log.npz", "metrics.json"])


def test_open_before_the_with_refuses_early_and_the_with_promotes(tmp_path):
    out = tmp_path / "run"
    (out).mkdir()
    (out / "log.npz").write_text("old")
    with pytest.raises(OutputError, match=r"not empty \(log\.npz\)"):
        RunFolder(out).open()  # refused before anything is simulated
    assert leftovers(out) == []
    folder = RunFolder(out, overwrite=True)
    staging = folder.open()
    with folder as same:
        assert same == staging
        finish_run(staging, {"complete": True})
    assert outputs.run_manifest(out) == {} and not (out / "log.npz").exists()
    assert outputs.run_manifest(tmp_path) is None  # no metrics.json
