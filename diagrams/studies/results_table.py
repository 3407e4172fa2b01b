"""A study's results table, OUT/results.csv: one line per job, appended as each ends.

Columns: run_id, the job's labels, status, message, the row's named numbers, the run
time and the job's scenarios. Cells are JSON (every float's digits), empty for None,
text as it is; a line cut short by an interruption is dropped on reading.
"""

import csv
import io
import json
import os
from pathlib import Path

from diagrams.metrics import STATUSES as RUN_STATUSES

RESULTS = "results.csv"
STATUSES = (*RUN_STATUSES, "failed")  # failed: the job raised, or its process died
RUN_TIME = "run_time [s]"  # the whole job in its worker


def one_line(text) -> str:
    return " ".join(str(text or "").split())


def header(label_columns: list[str], columns) -> list[str]:
    """The table's columns; a study's `status` (every row has one) comes once, first."""
    own = ("status", "message")
    rest = [c for c in columns if c not in own]
    return ["run_id", *label_columns, *own, *rest, RUN_TIME, "scenarios"]


def _cell(value) -> str:
    if value is None:
        return ""
    return value if isinstance(value, str) else json.dumps(value)


def _value(text: str):
    if text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


def read_results(path: Path) -> tuple[list[str] | None, list[dict[str, str]], bool]:
    """(header, complete rows as text, whether some lines were dropped) of a table.

    A row cut short by an interruption (the last line without its newline, a wrong
    number of cells, an unknown status, unreadable scenarios) is dropped.
    """
    path = Path(path)
    if not path.is_file():
        return None, [], False
    with open(path, newline="") as f:
        text = f.read()
    if not text:
        return None, [], False
    lines = list(csv.reader(io.StringIO(text)))
    head, body = lines[0], lines[1:]
    dropped = not text.endswith("\n")
    if dropped and body:
        body = body[:-1]
    rows = []
    for cells in body:
        row = dict(zip(head, cells, strict=False))
        try:
            complete = (
                len(cells) == len(head)
                and row["run_id"]
                and row["status"] in STATUSES
                and isinstance(json.loads(row["scenarios"]), list)
            )
        except (KeyError, ValueError):
            complete = False
        if complete:
            rows.append(row)
        else:
            dropped = True
    return head, rows, dropped


def decoded(row: dict[str, str], label_columns: list[str]) -> dict:
    """A table row with its numbers back as numbers (labels, status, message as text)."""
    text = {*label_columns, "run_id", "status", "message"}
    return {k: v if k in text else _value(v) for k, v in row.items()}


def write_table(path: Path, head: list[str], rows: list[dict]) -> None:
    from diagrams.outputs import atomic_write

    def write(tmp: Path):
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=head)
            writer.writeheader()
            writer.writerows(rows)

    atomic_write(path, write)


class ResultsWriter:
    """Appends one row at a time to results.csv, each on disk before the call returns."""

    def __init__(self, path: Path, head: list[str]):
        new = not path.is_file() or path.stat().st_size == 0
        self._file = open(path, "a", newline="")  # noqa: SIM115 (closed in close())
        self._writer = csv.writer(self._file)
        self._header = head
        if new:
            self._append(head)

    def _append(self, cells: list[str]) -> None:
        self._writer.writerow(cells)
        self._file.flush()
        os.fsync(self._file.fileno())

    def write(self, job, row: dict) -> None:
        """The row of `job` (a runner.Job: its key, labels and scenarios name it)."""
        values = {
            **row,
            "run_id": job.key,
            **dict(job.labels),
            "message": one_line(row.get("message")),
            "scenarios": json.dumps([[n, list(o)] for n, o in job.specs]),
        }
        self._append([_cell(values.get(name)) for name in self._header])

    def close(self) -> None:
        self._file.close()
