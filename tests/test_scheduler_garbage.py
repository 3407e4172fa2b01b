"""A Dask address whose socket answers random bytes fails in one line within the
connect timeout, before Dask's reader allocates what the bytes claim (issue 23)."""

import random
import socket
import threading
import time

import pytest

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.studies import runner

pytest.importorskip("distributed")


@pytest.fixture
def garbage_server():
    """A loopback server that answers each connection with random bytes (seeded)."""
    server = socket.create_server(("127.0.0.1", 0))
    server.settimeout(0.2)
    stop = threading.Event()

    def serve():
        rng = random.Random(0)
        while not stop.is_set():
            try:
                connection, _ = server.accept()
            except TimeoutError:
                continue
            with connection:
                connection.sendall(rng.randbytes(4096))
                time.sleep(0.5)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    yield f"tcp://127.0.0.1:{server.getsockname()[1]}"
    stop.set()
    thread.join()
    server.close()


def test_a_scheduler_answering_garbage_is_one_line_within_the_timeout(
    garbage_server, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(runner, "DASK_CONNECT_TIMEOUT", 3.0)
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01]}\n")
    start = time.monotonic()
    argv = ["sweep", str(sweep), "--scheduler", garbage_server, "--out", str(tmp_path / "out")]
    assert main(argv) == EXIT_BAD_INPUT
    assert time.monotonic() - start < 3.0 + 5.0  # the timeout, and the sweep's checks
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert err.startswith(f"error: --scheduler '{garbage_server}': answered, but not as a Dask")
