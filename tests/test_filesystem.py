"""Filesystem faults: a read-only place and a full disk, each one line, nothing half
written. They need a small filesystem of their own (a tmpfs mounted as root); elsewhere
they skip with the reason."""

import os
import subprocess
import time

import pytest

from contour_tracking.diagrams.cli import EXIT_WRITE_FAILED, main
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT


def _mounted(path, options: str):
    path.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small filesystem needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)])
    if done.returncode != 0:
        pytest.skip("this machine does not allow mounting a tmpfs")
    return path


@pytest.fixture
def read_only(tmp_path):
    path = _mounted(tmp_path / "ro", "ro,size=1m")
    yield path
    subprocess.run(["umount", str(path)], check=True)


@pytest.fixture
def small_disk(tmp_path):
    path = _mounted(tmp_path / "full", "size=256k")
    yield path
    subprocess.run(["umount", str(path)], check=True)


def test_a_read_only_place_is_refused_before_any_work(read_only, capsys):
    start = time.perf_counter()
    assert main(["run", "thesis_ch3", "--out", str(read_only / "run")]) == EXIT_BAD_INPUT
    assert time.perf_counter() - start < 2.0
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "not writable" in err and "Traceback" not in err


def test_a_full_disk_mid_run_is_one_line_and_leaves_no_half_folder(small_disk, capsys):
    out = small_disk / "run"
    code = main(["run", "thesis_ch3", "--set", "duration=2", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == EXIT_WRITE_FAILED, err
    assert err.startswith("error: ") and "No space left on device" in err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert list(small_disk.iterdir()) == []  # no staging folder, no partial run folder
