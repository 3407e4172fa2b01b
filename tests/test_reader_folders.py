"""`contour replay` and `contour export` check their folder as `contour figures` does:
metrics.json's file list, or one line and exit 2 (issue 23, class 4)."""

import numpy as np
import pytest

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT, verify_run_folder

READERS = [["replay"], ["export"], ["export", "--format", "mat"]]


@pytest.fixture(scope="module")
def run_folder(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "run"
    argv = ["run", "thesis_ch3", "--set", "duration=0.2", "--no-figures", "--out", str(out)]
    assert main(argv) == 0
    return out


def _copy(run_folder, tmp_path):
    import shutil

    return shutil.copytree(run_folder, tmp_path / "run")


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith("error: "), err
    return err


@pytest.mark.parametrize("command", READERS, ids=" ".join)
def test_a_truncated_log_is_one_line(run_folder, tmp_path, capsys, command):
    folder = _copy(run_folder, tmp_path)
    data = (folder / "log.npz").read_bytes()
    (folder / "log.npz").write_bytes(data[: len(data) // 2])
    assert main([command[0], str(folder), *command[1:]]) == EXIT_BAD_INPUT
    assert "log.npz: not the run's (its sha256 differs" in _one_line(capsys)


@pytest.mark.parametrize("command", READERS, ids=" ".join)
def test_a_truncated_log_without_a_file_list_is_one_line(run_folder, tmp_path, capsys, command):
    folder = _copy(run_folder, tmp_path)
    (folder / "metrics.json").unlink()  # a folder written before the file lists
    data = (folder / "log.npz").read_bytes()
    (folder / "log.npz").write_bytes(data[: len(data) // 2])
    assert main([command[0], str(folder), *command[1:]]) == EXIT_BAD_INPUT
    assert "log.npz: not a run's log" in _one_line(capsys)


def test_a_log_without_q_is_one_line(run_folder, tmp_path, capsys):
    folder = _copy(run_folder, tmp_path)
    (folder / "metrics.json").unlink()
    logs = dict(np.load(folder / "log.npz"))
    del logs["q"]
    np.savez(folder / "log.npz", **logs)
    assert main(["export", str(folder)]) == EXIT_BAD_INPUT
    assert "logs lack q" in _one_line(capsys)


@pytest.mark.parametrize("command", READERS, ids=" ".join)
def test_a_folder_that_is_not_a_run_folder_is_one_line(tmp_path, capsys, command):
    (tmp_path / "notes.txt").write_text("not a run")
    assert main([command[0], str(tmp_path), *command[1:]]) == EXIT_BAD_INPUT
    assert "not a run folder" in _one_line(capsys)
    assert main([command[0], str(tmp_path / "notes.txt"), *command[1:]]) == EXIT_BAD_INPUT
    assert "not a folder" in _one_line(capsys)


def test_replay_keeps_the_folder_one_run(run_folder, tmp_path, capsys):
    folder = _copy(run_folder, tmp_path)
    assert main(["replay", str(folder)]) == 0
    assert (folder / "replay.html").is_file() and verify_run_folder(folder) == []
    assert read_log(folder / "log.npz")["t"].size
