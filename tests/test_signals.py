"""Ctrl-C, SIGTERM and SIGKILL during a study: exit 130 at once with the finished rows
kept and counted in one line, and no worker process left behind. Outside the runner too
(`contour reproduce`'s simulations, a study's figure): one line saying what is written.

The sweep's first run is short (1 s simulated, a row within a second or two); the others
simulate 200 s each (about 10 s of CPU), so that a study which waited for its runs in
flight, or workers that outlived their parent, are seen well inside the limits below.
"""

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contour_tracking.diagrams.outputs import EXIT_INTERRUPTED
from contour_tracking.diagrams.studies.results_table import RESULTS, STATUSES

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux"), reason="reads /proc; workers die by prctl"
)

ROOT = Path(__file__).resolve().parents[1]
PLAN = "scenario: thesis_ch3\ngrid: {duration: [1, 200, 201, 202]}\n"
RUNS = 4
EXIT_WITHIN = 5.0  # s from the signal to the exit
GONE_WITHIN = 5.0  # s from the parent's death to its workers'


def children(pid: int) -> list[int]:
    """The processes whose parent is `pid` (any thread of it), from /proc."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry))
    return found


def alive(pid: int) -> bool:
    """Running (a zombie, dead but not yet reaped by its new parent, is not)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def rows(out: Path) -> list[dict]:
    """The table's complete lines (the study appends one per finished run)."""
    try:
        text = (out / RESULTS).read_text()
    except FileNotFoundError:
        return []
    complete = text[: text.rfind("\n") + 1]
    return list(csv.DictReader(complete.splitlines()))


@pytest.fixture
def study(tmp_path):
    """A 4-run sweep on 2 workers in its own process, once its first row is in the
    table: (process, out folder, its worker pids, its stderr's file). Whatever is left
    of it is killed. (Its stderr goes to a file: workers that outlive it would hold a
    pipe open.)"""
    plan = tmp_path / "plan.yaml"
    plan.write_text(PLAN)
    out = tmp_path / "out"
    err = tmp_path / "stderr.txt"
    command = [
        sys.executable,
        "-m",
        "contour_tracking.diagrams.cli",
        "sweep",
        str(plan),
        "--out",
        str(out),
    ]
    with open(err, "w") as stderr:
        process = subprocess.Popen(
            [*command, "--workers", "2"], cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr
        )
    workers = []
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and process.poll() is None and not rows(out):
            time.sleep(0.05)
        workers = children(process.pid)
        assert len(rows(out)) == 1 and len(workers) == 2, err.read_text()
        yield process, out, workers, err
    finally:
        for pid in [process.pid, *workers]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        process.wait()


def check_stopped(study, signum) -> None:
    process, out, workers, stderr = study
    kept = rows(out)
    start = time.monotonic()
    process.send_signal(signum)  # to the study's process alone
    try:
        code = process.wait(timeout=EXIT_WITHIN)
    except subprocess.TimeoutExpired:
        code = None
    seconds = time.monotonic() - start
    assert code == EXIT_INTERRUPTED, f"exit {code} after {seconds:.1f} s"
    err = stderr.read_text()
    # The finished rows are kept, and the message counts exactly those.
    now = rows(out)
    assert len(now) >= len(kept) and all(r["status"] in STATUSES for r in now)
    assert {r["run_id"] for r in kept} <= {r["run_id"] for r in now}
    message = f"interrupted: {len(now)} of {RUNS} rows are in {out / RESULTS}"
    assert said(err) == [f"{message}; the same command runs the rest"], err
    # The workers went with it.
    deadline = time.monotonic() + 2
    while time.monotonic() < deadline and any(alive(p) for p in workers):
        time.sleep(0.05)
    assert not any(alive(p) for p in workers)


def said(err: str) -> list[str]:
    """stderr's lines but the progress bar's ("[####....] 1/4 runs, ...")."""
    return [line for line in err.splitlines() if not line.startswith("[")]


def test_sigint_stops_a_study_at_once_keeping_and_counting_its_rows(study):
    check_stopped(study, signal.SIGINT)


def test_sigterm_stops_a_study_as_ctrl_c_does(study):
    check_stopped(study, signal.SIGTERM)


def test_the_workers_die_with_a_study_killed_outright(study):
    process, out, workers, _ = study
    assert all(alive(p) for p in workers)
    process.send_signal(signal.SIGKILL)
    process.wait()
    start = time.monotonic()
    while time.monotonic() - start < GONE_WITHIN and any(alive(p) for p in workers):
        time.sleep(0.05)
    assert [p for p in workers if alive(p)] == [], "workers outlived their parent"
    assert len(rows(out)) >= 1


STUDIES = {  # command → its file, whose two runs are never simulated (see below)
    "sweep": "scenario: thesis_ch3\ngrid: {duration: [1, 2]}\n",
    "ablate": "scenario: thesis_ch3\nvariants: {a: [], b: ['duration=2']}\n",
}


@pytest.mark.parametrize("command", STUDIES)
def test_an_interrupted_study_says_what_it_kept_in_one_line(
    tmp_path, monkeypatch, capsys, command
):
    from contour_tracking.diagrams.cli import main
    from contour_tracking.diagrams.studies import runner

    def interrupted(*args):  # Ctrl-C while the runs are in flight
        raise KeyboardInterrupt

    monkeypatch.setattr(runner, "_execute", interrupted)
    plan = tmp_path / "plan.yaml"
    plan.write_text(STUDIES[command])
    out = tmp_path / "out"
    assert main([command, str(plan), "--out", str(out)]) == EXIT_INTERRUPTED
    err = capsys.readouterr().err
    assert said(err) == [
        f"interrupted: 0 of 2 rows are in {out / RESULTS}; the same command runs the rest"
    ], err


# Signals outside the runner: `contour reproduce`'s own simulations, and a study drawing
# its figure once its table is complete. Each is run by a script that makes that phase
# long (RUNS of 200 s, a figure that takes a minute), then signalled in it.

LONG_REPRODUCTION = """
import sys
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.studies import reproduce
from contour_tracking.diagrams.studies.runner import install_signal_handlers

reproduce.RUNS = [(f, n, [*o, "duration=200"]) for f, n, o in reproduce.RUNS]
install_signal_handlers()
sys.exit(main(sys.argv[1:]))
"""

SLOW_FIGURE = """
import sys, time
from pathlib import Path
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.studies import sweep
from contour_tracking.diagrams.studies.runner import install_signal_handlers

def slow(rows, plan):
    Path(sys.argv[1]).touch()  # the table is complete: its figure is being drawn
    time.sleep(60)

sweep.plot_figure = slow
install_signal_handlers()
sys.exit(main(sys.argv[2:]))
"""
OUT_FILES = ("figures", "report.md", "claims.json")  # a reproduction's, beside its runs


def stop(process: subprocess.Popen, signum) -> int | None:
    """Signals `process`; its exit code, or None if it has not exited within EXIT_WITHIN."""
    process.send_signal(signum)
    try:
        return process.wait(timeout=EXIT_WITHIN)
    except subprocess.TimeoutExpired:
        return None


def test_sigterm_while_reproduce_simulates_says_nothing_was_written(tmp_path):
    from contour_tracking.diagrams.studies.reproduce import RUNS

    out, err = tmp_path / "r", tmp_path / "stderr.txt"
    command = [sys.executable, "-c", LONG_REPRODUCTION, "reproduce", "--out", str(out)]
    with open(err, "w") as stderr:
        process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr)
    workers = []
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and process.poll() is None and len(workers) < 2:
            time.sleep(0.05)
            workers = children(process.pid)
        assert len(workers) == 2, err.read_text()  # simulating on its 2 worker processes
        code = stop(process, signal.SIGTERM)
        assert code == EXIT_INTERRUPTED, err.read_text()
        outputs = [*(out / folder for folder, _, _ in RUNS), *(out / n for n in OUT_FILES)]
        assert said(err.read_text()) == [
            "interrupted: written: nothing; not written (as it was before): "
            + ", ".join(map(str, outputs))
        ]
        assert not out.exists() or list(out.iterdir()) == []
        deadline = time.monotonic() + GONE_WITHIN
        while time.monotonic() < deadline and any(alive(p) for p in workers):
            time.sleep(0.05)
        assert not any(alive(p) for p in workers)
    finally:
        for pid in [process.pid, *workers]:
            if alive(pid):
                os.kill(pid, signal.SIGKILL)
        process.wait()


def test_sigint_while_a_study_draws_its_figure_says_the_table_is_complete(tmp_path):
    plan, out = tmp_path / "plan.yaml", tmp_path / "out"
    plan.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01, 0.02]}\n")
    drawing, err = tmp_path / "drawing", tmp_path / "stderr.txt"
    sweep = ["sweep", str(plan), "--out", str(out), "--workers", "1"]
    command = [sys.executable, "-c", SLOW_FIGURE, str(drawing), *sweep]
    with open(err, "w") as stderr:
        process = subprocess.Popen(command, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and process.poll() is None and not drawing.exists():
            time.sleep(0.05)
        assert drawing.exists(), err.read_text()
        assert stop(process, signal.SIGINT) == EXIT_INTERRUPTED, err.read_text()
        assert said(err.read_text()) == [
            f"interrupted: written: {out / RESULTS} (all 2 rows); not written (as it was "
            f"before): {out / 'sweep.png'}; the same command writes the rest from the table, "
            "rerunning no run"
        ]
        assert len(rows(out)) == 2 and not (out / "sweep.png").exists()
    finally:
        if alive(process.pid):
            os.kill(process.pid, signal.SIGKILL)
        process.wait()
