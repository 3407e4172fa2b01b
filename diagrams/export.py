"""A run folder's log as CSV or MATLAB: every logged signal with its unit, from the schema.

`contour export FOLDER --format csv` writes FOLDER/log.csv: one header row, then one row
per sample. A single-column signal's header is its name and unit (`F_N [N]`); a signal
of several columns has one column each, named by the schema's column name where that
name is its own (`q1 [rad]`, `U_PID_V [N]`, `Γ1 [N]`) and by signal and column where
the schema uses the name elsewhere too (`F_measured.x [N]` beside `x [m]`,
`tau.base [N·m]` beside `tau_cmd.base [N·m]`). Values are written with 17 significant
digits, so they read back bit for bit.

`--format mat` writes FOLDER/log.mat (scipy.io.savemat, the `mat` extra): each signal a
variable (a column per schema column, a row per sample), a `units` struct (signal →
unit) and a `columns` struct (signal → its columns' names, for the signals that have
several).
"""

import csv
import errno
import io
import os
from collections import Counter
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.log_schema import LOG_SIGNALS, SIGNALS, LogError, read_log
from contour_tracking.diagrams.outputs import atomic_write

FORMATS = ("csv", "mat")
MAT_NEEDS_SCIPY = "--format mat needs scipy: pip install contour-tracking[mat]"


class ExportError(ValueError):
    """An export that cannot be made (scipy missing for MAT), one line."""


# A column name the schema gives to more than one signal, or that is a signal's name.
_SHARED = {
    name
    for name, count in Counter(
        [c for s in LOG_SIGNALS for c in s.columns] + [s.name for s in LOG_SIGNALS]
    ).items()
    if count > 1
}


def column_names(name: str) -> list[str]:
    """The CSV names of the signal's columns, without units: ["F_N"], ["q1", "q2"],
    ["F_measured.x", "F_measured.y"]."""
    columns = SIGNALS[name].columns
    if not columns:
        return [name]
    return [f"{name}.{c}" if c in _SHARED else c for c in columns]


def column_headers(name: str) -> list[str]:
    """The CSV headers of the signal's columns, with its unit: ["q1 [rad]", "q2 [rad]"]."""
    return [f"{column} [{SIGNALS[name].unit}]" for column in column_names(name)]


def _read(folder: Path) -> dict[str, np.ndarray]:
    path = folder / "log.npz"
    if not path.is_file():
        raise FileNotFoundError(errno.ENOENT, os.strerror(errno.ENOENT), str(path))
    logs = read_log(path)
    lengths = {name: len(values) for name, values in logs.items()}
    if len(set(lengths.values())) > 1:
        raise LogError(f"{path}: not a run's log (the signals' lengths differ: {lengths})")
    return logs


def csv_text(logs: dict[str, np.ndarray]) -> str:
    """log.csv: the header row, then a row per sample, the signals in the log's order."""
    headers = [h for name in logs for h in column_headers(name)]
    rows = len(logs["t"])
    table = np.column_stack([np.asarray(v, dtype=float).reshape(rows, -1) for v in logs.values()])
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerow(headers)
    np.savetxt(out, table, fmt="%.17g", delimiter=",")
    return out.getvalue()


def _write_mat(logs: dict[str, np.ndarray], path: Path) -> Path:
    try:
        from scipy.io import savemat  # the `mat` extra, only for this format
    except ImportError:
        raise ExportError(MAT_NEEDS_SCIPY) from None
    variables = dict(logs)
    variables["units"] = {name: SIGNALS[name].unit for name in logs}
    variables["columns"] = {
        name: np.array(SIGNALS[name].columns, dtype=object)
        for name in logs
        if SIGNALS[name].columns
    }
    return atomic_write(path, lambda tmp: savemat(tmp, variables, oned_as="column"))


def export_folder(folder, fmt: str) -> list[Path]:
    """FOLDER/log.csv or FOLDER/log.mat from FOLDER/log.npz; the files written.

    Raises FileNotFoundError naming FOLDER/log.npz when there is none, ExportError when
    the MAT format's scipy is not installed."""
    if fmt not in FORMATS:
        raise ExportError(f"format {fmt!r}: must be one of {', '.join(FORMATS)}")
    folder = Path(folder)
    logs = _read(folder)
    if fmt == "csv":
        text = csv_text(logs)
        return [
            atomic_write(folder / "log.csv", lambda tmp: tmp.write_text(text, encoding="utf-8"))
        ]
    return [_write_mat(logs, folder / "log.mat")]
