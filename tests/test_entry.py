"""The `contour` console script (diagrams/entry.py): a signal while it starts or while
a run simulates ends in one line and exit 130, never a traceback."""

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
START = [
    sys.executable,
    "-c",
    "import sys; from contour_tracking.diagrams.entry import main; sys.exit(main())",
]


def _signal_after(delay: float, signum: int, tmp_path) -> subprocess.CompletedProcess:
    out = str(tmp_path / "run")
    command = [*START, "run", "thesis_ch3", "--set", "duration=120", "--out", out]
    process = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    time.sleep(delay)
    process.send_signal(signum)
    out, err = process.communicate(timeout=30)
    return subprocess.CompletedProcess(command, process.returncode, out, err)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_modules_load_is_one_line(tmp_path, signum):
    done = _signal_after(0.15, signum, tmp_path)
    assert done.returncode == 130, done.stderr
    assert "Traceback" not in done.stderr and done.stderr.count("\n") == 1


def test_sigterm_during_a_run_keeps_its_logs(tmp_path):
    done = _signal_after(4.0, signal.SIGTERM, tmp_path)  # the imports take ~1-2 s
    assert done.returncode == 130, done.stderr
    assert "Traceback" not in done.stderr
    assert "the logs up to then are written" in done.stderr
    assert (tmp_path / "run" / "log.npz").is_file()
