"""A small benchmark on a real Dask cluster (a `dask scheduler` and two `dask worker`
processes on localhost) with a file plug-in loaded: the same rows as a local run, bit
for bit, but for the timings; the processes started here are stopped here."""

import csv
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_plugins import PLUGIN  # the hold-still controller, a file plug-in

DASK = Path(sys.executable).parent / "dask"
CONTOUR = [sys.executable, "-m", "contour_tracking.diagrams.cli"]
SUITE = """
plugins: [hold_still.py]
cases:
  line: {scenario: thesis_ch3, overrides: ["duration=0.8"], steady_from: 0.6}
variations:
  sensor: {ideal: [], noisy: ["sensor.noise_std=0.5"]}
seeds: 2
controllers: [hold_still, parallel]
"""
TIMINGS = {"wall_time [s]", "run_time [s]"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rows(folder: Path) -> dict[str, dict]:
    with open(folder / "results.csv", newline="") as f:
        return {
            r["run_id"]: {k: v for k, v in r.items() if k not in TIMINGS}
            for r in csv.DictReader(f)
        }


def test_a_suite_on_a_dask_cluster_gives_the_local_rows(tmp_path):
    pytest.importorskip("distributed")
    from distributed import Client

    (tmp_path / "hold_still.py").write_text(PLUGIN)
    (tmp_path / "suite.yaml").write_text(SUITE)
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    started = [
        subprocess.Popen(
            [DASK, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            cwd=tmp_path,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    ]
    try:
        time.sleep(1.0)
        for _ in range(2):
            started.append(
                subprocess.Popen(
                    [DASK, "worker", address, "--nthreads", "1", "--no-dashboard"],
                    cwd=tmp_path,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                )
            )
        with Client(address, timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
        common = ["benchmark", "suite.yaml", "--plugin", "hold_still.py"]
        on_dask = subprocess.run(
            [*CONTOUR, *common, "--out", "dask", "--scheduler", address],
            cwd=tmp_path,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert on_dask.returncode == 0, on_dask.stderr
    finally:
        for process in reversed(started):
            process.terminate()
        for process in started:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    local = subprocess.run(
        [*CONTOUR, *common, "--out", "local", "--workers", "1"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert local.returncode == 0, local.stderr
    dask_rows, local_rows = _rows(tmp_path / "dask"), _rows(tmp_path / "local")
    assert len(local_rows) == 6  # 2 controllers × (the ideal case + 2 noise seeds)
    assert {r["controller"] for r in local_rows.values()} == {"hold_still", "parallel"}
    assert dask_rows == local_rows
