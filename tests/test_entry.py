"""The `contour` console script (diagrams/entry.py): a signal while it starts or while
a run simulates ends in one line and exit 130, never a traceback."""

import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The child prints "loading" on stdout as the entry point starts to import diagrams.cli
# (an audit hook on the import, after main() has blocked the signals): the moment the
# modules load, whatever the machine's load.
START = [
    sys.executable,
    "-c",
    "import sys; sys.addaudithook(lambda event, args: event == 'import' and "
    "args[0] == 'contour_tracking.diagrams.cli' and print('loading', flush=True)); "
    "from contour_tracking.diagrams.entry import main; sys.exit(main())",
]


def _signal_when(ready, signum: int, tmp_path) -> subprocess.CompletedProcess:
    """Starts a long run, reads lines of `ready(process)`'s stream until the first,
    then sends `signum`; the process's outputs, that first line included."""
    out = str(tmp_path / "run")
    command = [*START, "run", "thesis_ch3", "--set", "duration=120", "--out", out]
    process = subprocess.Popen(
        command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    stream = ready(process)
    first = stream.readline()
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    if stream is process.stdout:
        out = first + out
    else:
        err = first + err
    return subprocess.CompletedProcess(command, process.returncode, out, err)


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_while_the_modules_load_is_one_line(tmp_path, signum):
    """Sent when the child says its modules start to load, not after a fixed sleep."""
    done = _signal_when(lambda process: process.stdout, signum, tmp_path)
    assert done.stdout.startswith("loading\n"), done.stdout
    assert done.returncode == 130, done.stderr
    assert done.stderr == "interrupted while starting: nothing was run\n", done.stderr


def test_sigterm_during_a_run_keeps_its_logs(tmp_path):
    """Sent at the run's first progress line (after 3 s of simulating), not after a
    fixed sleep that a loaded machine's imports may outlast."""
    done = _signal_when(lambda process: process.stderr, signal.SIGTERM, tmp_path)
    assert done.stderr.startswith("[") and "s simulated" in done.stderr.splitlines()[0]
    assert done.returncode == 130, done.stderr
    assert "Traceback" not in done.stderr
    assert "the logs up to then are written" in done.stderr
    assert (tmp_path / "run" / "log.npz").is_file()
