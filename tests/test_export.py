"""`contour export`: a run folder's log as CSV or MATLAB, every signal with its unit."""

import csv
import sys

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.export import MAT_NEEDS_SCIPY, column_headers, export_folder
from contour_tracking.diagrams.log_schema import SIGNALS, read_log, write_log
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.scenario import load_scenario


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A folder with the log of half a second of chapter 4 (the fuzzy tuner's Γ too)."""
    folder = tmp_path_factory.mktemp("run")
    write_log(folder / "log.npz", simulate(load_scenario("thesis_ch4", ["duration=0.5"])).logs)
    return folder


def test_csv_holds_every_signal_column_with_its_unit_and_reads_back_exactly(folder):
    (path,) = export_folder(folder, "csv")
    assert path == folder / "log.csv"
    logs = read_log(folder / "log.npz")
    with path.open(encoding="utf-8", newline="") as file:
        header = next(csv.reader(file))
    table = np.loadtxt(path, delimiter=",", skiprows=1, encoding="utf-8", ndmin=2)
    assert table.shape == (len(logs["t"]), len(header)) and len(set(header)) == len(header)
    column = 0
    for name, values in logs.items():
        values = values.reshape(len(values), -1)
        width = values.shape[1]
        assert header[column : column + width] == column_headers(name)
        assert all(h.endswith(f" [{SIGNALS[name].unit}]") for h in column_headers(name))
        np.testing.assert_array_equal(table[:, column : column + width], values, err_msg=name)
        column += width
    assert column == len(header)
    for expected in ("t [s]", "q.q1 [rad]", "q.q2 [rad]", "F_N [N]", "x [m]", "Γ1 [N]"):
        assert expected in header
    # A column name the schema uses twice is the signal's and the column's.
    assert {"tau.base [N·m]", "tau_cmd.base [N·m]", "F_measured.x [N]"} <= set(header)


def test_mat_holds_every_signal_and_its_unit_and_reads_back_exactly(folder):
    from scipy.io import loadmat

    (path,) = export_folder(folder, "mat")
    assert path == folder / "log.mat"
    logs = read_log(folder / "log.npz")
    mat = loadmat(path)
    for name, values in logs.items():
        np.testing.assert_array_equal(mat[name].reshape(values.shape), values, err_msg=name)
    simple = loadmat(path, simplify_cells=True)
    assert simple["units"] == {name: SIGNALS[name].unit for name in logs}
    assert list(simple["columns"]["q"]) == ["q1", "q2"]
    assert list(simple["columns"]["gamma"]) == ["Γ1", "Γ2"]


def test_export_through_the_cli_says_what_it_wrote(folder, capsys):
    assert main(["export", str(folder)]) == 0
    assert capsys.readouterr().out == f"wrote {folder / 'log.csv'}\n"


@pytest.mark.parametrize("fmt", ["csv", "mat"])
def test_a_folder_without_a_log_is_one_line_naming_it(tmp_path, capsys, fmt):
    with pytest.raises(FileNotFoundError) as info:
        export_folder(tmp_path, fmt)
    assert info.value.filename == str(tmp_path / "log.npz")
    assert main(["export", str(tmp_path), "--format", fmt]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == f"error: {tmp_path}: not a run folder (no metrics.json, no log.npz)\n"
    assert not list(tmp_path.iterdir())


def test_mat_without_scipy_is_one_line_saying_what_to_install(folder, capsys, monkeypatch):
    (folder / "log.mat").unlink(missing_ok=True)
    monkeypatch.setitem(sys.modules, "scipy", None)  # `import scipy.io` raises ImportError
    monkeypatch.setitem(sys.modules, "scipy.io", None)
    assert main(["export", str(folder), "--format", "mat"]) == EXIT_BAD_INPUT
    assert capsys.readouterr().err == f"error: {MAT_NEEDS_SCIPY}\n"
    assert MAT_NEEDS_SCIPY == "--format mat needs scipy: pip install contour-tracking[mat]"
    assert not (folder / "log.mat").exists()
