"""Results tables that were edited by hand, written by two studies at once, or pointed at
a Dask scheduler that is not one: a warning, a rerun or a one-line error, never a
traceback or a doubled row."""

import fcntl
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.studies import runner
from contour_tracking.diagrams.studies.results_table import RESULTS, read_results

ROOT = Path(__file__).resolve().parents[1]
STIFFNESSES = (1e4, 2e4, 3e4)
FORCE = "force [N]"


def quick_worker(scenario) -> dict:
    """A row without simulating: what the table holds is all these tests look at."""
    return {"status": "ok", "message": f"k_wall {scenario.wall.k_wall:g}", FORCE: 1.5}


def jobs() -> list[runner.Job]:
    return [runner.job({"wall": k}, ("thesis_ch3", [f"wall.k_wall={k}"])) for k in STIFFNESSES]


def run(out: Path) -> runner.Outcome:
    return runner.run_jobs(
        jobs(), out, worker=quick_worker, columns=[FORCE], workers=1, progress=False
    )


def table_lines(out: Path) -> list[bytes]:
    return (out / RESULTS).read_bytes().splitlines(keepends=True)


def warnings_of(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("warning: ")]


def test_hand_edited_rows_that_do_not_decode_are_dropped_named_and_rerun(tmp_path, capsys):
    first = run(tmp_path)
    assert first.executed == 3
    head, *rows = table_lines(tmp_path)
    force = head.decode().rstrip("\r\n").split(",").index(FORCE)

    def with_cell(line: bytes, index: int, value: bytes) -> bytes:
        cells = line.rstrip(b"\r\n").split(b",")
        cells[index] = value
        return b",".join(cells) + b"\r\n"

    status = head.decode().split(",").index("status")
    edited = [
        with_cell(rows[0], force, b"about 1.5"),  # a number column holding text
        with_cell(rows[1], status, b"fine"),  # a status not in STATUSES
        rows[2].replace(b"k_wall", b"k_w\xe4ll"),  # Latin-1, not UTF-8
    ]
    (tmp_path / RESULTS).write_bytes(head + b"".join(edited))
    capsys.readouterr()

    again = run(tmp_path)
    err = capsys.readouterr().err
    assert "Traceback" not in err
    warned = warnings_of(err)
    assert len(warned) == 3, err
    for line_number, what in zip((2, 3, 4), ("about 1.5", "fine", "UTF-8"), strict=True):
        (line,) = [w for w in warned if f"line {line_number} " in w]
        assert str(tmp_path / RESULTS) in line and what in line, line
    # Each dropped row ran again; the table is whole, and the next run needs nothing.
    assert again.executed == 3 and again.counts["ok"] == 3
    assert [r[FORCE] for r in again.rows] == [1.5] * 3
    assert run(tmp_path).executed == 0
    assert warnings_of(capsys.readouterr().err) == []
    assert len(read_results(tmp_path / RESULTS)[1]) == 3


def test_a_hand_edited_row_among_good_ones_costs_only_its_own_run(tmp_path, capsys):
    run(tmp_path)
    head, *rows = table_lines(tmp_path)
    # One good row twice (a paste), and one row's numbers in a spreadsheet's decimal comma.
    bad = rows[2].replace(b",1.5,", b',"1,5",')
    assert bad != rows[2]
    (tmp_path / RESULTS).write_bytes(head + rows[0] + rows[1] + rows[0] + bad)
    capsys.readouterr()
    again = run(tmp_path)
    warned = warnings_of(capsys.readouterr().err)
    assert again.executed == 1, warned
    assert any("line 4 " in w and "second row" in w for w in warned), warned
    assert any("line 5 " in w and "1,5" in w for w in warned), warned
    # No run twice in the table.
    ids = [r["run_id"] for r in read_results(tmp_path / RESULTS)[1]]
    assert sorted(ids) == sorted(j.key for j in jobs())


def test_a_header_that_does_not_read_is_one_line_runner_error(tmp_path, capsys):
    run(tmp_path)
    head, *rows = table_lines(tmp_path)
    path = tmp_path / RESULTS
    path.write_bytes(head.replace(b"status", b"st\xffatus") + b"".join(rows))
    with pytest.raises(runner.RunnerError, match=r"line 1, the header, is not UTF-8") as error:
        run(tmp_path)
    assert "\n" not in str(error.value) and str(path) in str(error.value)
    # The command line: exit 2, one line, no traceback; the table is left as it was.
    plan = tmp_path / "plan.yaml"
    plan.write_text('scenario: thesis_ch3\ncommon: ["duration=0.1"]\ngrid: {wall.k_wall: [1e4]}\n')
    out = tmp_path / "sweep"
    out.mkdir()
    (out / RESULTS).write_bytes(b"\xff\xfe" + head)
    capsys.readouterr()
    assert main(["sweep", str(plan), "--out", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    assert (out / RESULTS).read_bytes() == b"\xff\xfe" + head


def test_a_last_row_whose_end_of_line_an_editor_dropped_is_kept(tmp_path, capsys):
    run(tmp_path)
    path = tmp_path / RESULTS
    path.write_bytes(path.read_bytes().rstrip(b"\r\n"))
    capsys.readouterr()
    assert run(tmp_path).executed == 0
    assert warnings_of(capsys.readouterr().err) == []
    assert path.read_bytes().endswith(b"\n")  # rewritten whole: the next row gets its line
    # Cut inside the row, it is an interrupted write: dropped, said, and run again.
    path.write_bytes(path.read_bytes()[:-30])
    assert run(tmp_path).executed == 1
    (warned,) = warnings_of(capsys.readouterr().err)
    assert "line 4 dropped (cut short" in warned


def test_a_header_saved_with_a_byte_order_mark_still_reads(tmp_path):
    run(tmp_path)
    path = tmp_path / RESULTS
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes())  # as a spreadsheet saves UTF-8
    assert run(tmp_path).executed == 0


def test_a_second_study_into_a_folder_being_written_is_refused(tmp_path):
    # A first sweep whose runs take a while, in its own process.
    plan = tmp_path / "plan.yaml"
    plan.write_text("scenario: thesis_ch3\ngrid: {duration: [0.5, 200, 201]}\n")
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "contour_tracking.diagrams.cli",
        "sweep",
        str(plan),
        "--out",
        str(out),
    ]
    first = subprocess.Popen([*command, "--workers", "1"], cwd=ROOT, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 20
        while time.monotonic() < deadline and not _rows(out):
            time.sleep(0.05)
        assert _rows(out) == 1
        # The same sweep again, while the first writes: refused, naming the first.
        second = subprocess.run(
            [*command, "--workers", "1"], cwd=ROOT, capture_output=True, text=True, timeout=15
        )
        assert second.returncode == 2, second.stderr
        assert f"being written by another study (pid {first.pid})" in second.stderr
        assert second.stderr.count("\n") == 1, second.stderr
        assert _rows(out) == 1  # nothing added by the second
    finally:
        first.send_signal(signal.SIGKILL)
        first.wait()
    # The kernel released the lock with the process (its workers do not hold it): the
    # folder can be written again.
    with open(out / runner.LOCK) as f:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)


def test_the_lock_names_the_pid_holding_it(tmp_path):
    with open(tmp_path / runner.LOCK, "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX)
        held.write("4242\n")
        held.flush()
        with pytest.raises(runner.RunnerError, match=r"another study \(pid 4242\)"):
            run(tmp_path)
    assert not (tmp_path / RESULTS).exists()
    assert run(tmp_path).executed == 3  # once it is released


def _rows(out: Path) -> int:
    path = out / RESULTS
    return len(path.read_bytes().splitlines()) - 1 if path.is_file() else 0


@pytest.mark.parametrize(
    "address", ["nonsense", "tcp://host", "tcp://host:port", "http://host:8786", "tcp://:8786"]
)
def test_a_dask_address_that_is_not_one_is_refused_before_anything_runs(tmp_path, address):
    out = tmp_path / "out"
    start = time.monotonic()
    with pytest.raises(runner.RunnerError, match="not a Dask scheduler address") as error:
        runner.run_jobs(jobs(), out, worker=quick_worker, columns=[FORCE], scheduler=address)
    assert "\n" not in str(error.value) and repr(address) in str(error.value)
    assert time.monotonic() - start < 1.0 and not out.exists()


def test_dask_addresses_that_are_accepted():
    for address in ("tcp://127.0.0.1:8786", "scheduler.example:8786", "tls://[::1]:8786"):
        runner.check_scheduler(address)
    with pytest.raises(runner.RunnerError, match="--dask-local"):
        runner.check_scheduler("local:0")


SILENT = """
import socket, sys, threading, time
server = socket.create_server(("127.0.0.1", 0))
accepted = []
threading.Thread(target=lambda: [accepted.append(server.accept()) for _ in iter(int, 1)],
                 daemon=True).start()
from contour_tracking.diagrams.studies import runner
runner.DASK_CONNECT_TIMEOUT = 1.0  # s; 10 s is the study's
job = runner.job({"a": 1}, ("thesis_ch3", ["duration=0.1"]))
start = time.monotonic()
try:
    runner.run_jobs([job], sys.argv[1], scheduler=f"tcp://127.0.0.1:{server.getsockname()[1]}")
except runner.RunnerError as error:
    print(f"{time.monotonic() - start:.2f} {error}")
"""


def test_a_scheduler_that_accepts_but_never_answers_fails_within_the_timeout(tmp_path):
    pytest.importorskip("distributed")
    # In its own process: the Dask client's threads never meet this process's forks.
    done = subprocess.run(
        [sys.executable, "-c", SILENT, str(tmp_path / "out")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert done.returncode == 0, done.stderr
    seconds, message = done.stdout.strip().split(" ", 1)
    assert float(seconds) < 3.0, done.stdout
    assert "no Dask scheduler answered within 1 s" in message and "\n" not in message
    assert not (tmp_path / "out" / RESULTS).exists() or _rows(tmp_path / "out") == 0
    assert runner.DASK_CONNECT_TIMEOUT == 10.0  # the stated timeout


def test_rows_with_text_values_and_odd_labels_read_back(tmp_path):
    """What the writer writes always reads back: a text value is JSON, a label with a
    line break stays on its line."""

    label = {"wall": 'two\nlines, "quoted"'}
    job = runner.job(label, ("thesis_ch3", ["duration=0.1"]))
    outcome = runner.run_jobs(
        [job], tmp_path, worker=text_worker, columns=["kind"], workers=1, progress=False
    )
    assert outcome.rows[0]["kind"] == "1.5" and outcome.rows[0]["wall"] == 'two lines, "quoted"'
    assert len(table_lines(tmp_path)) == 2
    assert (
        runner.run_jobs(
            [job], tmp_path, worker=text_worker, columns=["kind"], workers=1, progress=False
        ).executed
        == 0
    )


def text_worker(scenario) -> dict:
    return {"status": "ok", "message": "", "kind": "1.5"}  # text that looks like a number
