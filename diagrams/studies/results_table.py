"""A study's results table, OUT/results.csv: one line per job, appended as each ends.

Columns: run_id, the job's labels, status, message, the row's named values, the run
time and the job's scenarios. Value cells are JSON (every float's digits), empty for
None; labels, status and message are text as it is. The file is UTF-8, one row per
line (no cell holds a line break).

Reading forgives what an interruption or a hand edit leaves: a row that does not decode
(cut short, the wrong number of cells, a status not in STATUSES, a value cell that is not
JSON, bytes that are not UTF-8, a second row for one run) is dropped, with a one-line
warning naming the file and the line, and its run runs again. A header that does not
read is a one-line RunnerError.
"""

import csv
import json
import os
import sys
from pathlib import Path

from contour_tracking.diagrams.metrics import STATUSES as RUN_STATUSES
from contour_tracking.diagrams.scenario import ScenarioError

RESULTS = "results.csv"
STATUSES = (*RUN_STATUSES, "failed")  # failed: the job raised, or its process died
RUN_TIME = "run_time [s]"  # the whole job in its worker
TEXT = ("run_id", "status", "message", "scenarios")  # besides the labels: not values


class RunnerError(ScenarioError):
    """A study that cannot run or finish, with the file or field in the message
    (diagrams.studies.runner's, defined here for the table's own errors)."""


def one_line(text) -> str:
    return " ".join(str(text or "").split())


def text_cell(value) -> str:
    """A text cell as the table holds it: as it is, but on one line (one row per line)."""
    return str(value).replace("\r", " ").replace("\n", " ")


def header(label_columns: list[str], columns) -> list[str]:
    """The table's columns; a study's `status` (every row has one) comes once, first."""
    own = ("status", "message")
    rest = [c for c in columns if c not in own]
    return ["run_id", *label_columns, *own, *rest, RUN_TIME, "scenarios"]


def labels_of(head: list[str]) -> list[str]:
    """A header's label columns: those between run_id and status."""
    return head[1 : head.index("status")]


def _text_columns(head: list[str]) -> set[str]:
    return {*TEXT, *labels_of(head)}


def _value(text: str):
    if text == "":
        return None
    try:
        return json.loads(text)
    except ValueError:
        return text


def _header_of(path: Path, line: bytes) -> list[str]:
    """The header's cells; RunnerError when it is not a results table's."""

    def unreadable(why: str) -> RunnerError:
        return RunnerError(
            f"{path}: line 1, the header, {why}; it is not a results table this code can "
            "read: use another output folder, or move the file"
        )

    try:
        text = line.rstrip(b"\r").decode("utf-8-sig")  # an editor's byte-order mark is fine
    except UnicodeDecodeError as error:
        raise unreadable(f"is not UTF-8 text ({error.reason} at byte {error.start})") from None
    try:
        rows = list(csv.reader([text]))
    except csv.Error as error:
        raise unreadable(f"is not CSV ({error})") from None
    head = rows[0] if len(rows) == 1 else []
    missing = [c for c in TEXT if c not in head]
    if missing:
        raise unreadable(f"lacks the column{'s' if len(missing) > 1 else ''} {', '.join(missing)}")
    if head[0] != "run_id" or head.index("status") + 1 != head.index("message"):
        raise unreadable("does not start run_id, labels, status, message")
    repeated = sorted({c for c in head if head.count(c) > 1})
    if repeated:
        raise unreadable(f"repeats the column {repeated[0]}")
    if "" in head:
        raise unreadable("has a column without a name")
    return head


def _why_not(cells: list[str], head: list[str], text: set[str]) -> str | None:
    """Why a row's cells are not a complete row (None when they are)."""
    if len(cells) != len(head):
        return f"{len(cells)} cells where the header has {len(head)}"
    row = dict(zip(head, cells, strict=True))
    if not row["run_id"]:
        return "no run_id"
    if row["status"] not in STATUSES:
        return f"status {row['status'][:40]!r} is not one of {', '.join(STATUSES)}"
    try:
        scenarios = json.loads(row["scenarios"])
    except ValueError:
        scenarios = None
    if not isinstance(scenarios, list):
        return f"its scenarios {row['scenarios'][:40]!r} are not a JSON list"
    for name, cell in row.items():
        if name not in text and cell != "":
            try:
                json.loads(cell)
            except ValueError:
                return f"{name} is {cell[:40]!r}, not a number"
    return None


def read_results(
    path: Path, warn: bool = True
) -> tuple[list[str] | None, list[dict[str, str]], bool]:
    """(header, complete rows as text, whether some lines were dropped) of a table.

    The bytes are decoded line by line; a line that is not a complete row (see the
    module's docstring) is dropped, with a warning on stderr naming the file and the
    line unless `warn` is false. A header that does not read raises RunnerError; a
    file without a complete first line is no table (None, [], True: it is rewritten).
    """
    path = Path(path)
    if not path.is_file():
        return None, [], False
    data = path.read_bytes()
    if not data:
        return None, [], False
    lines = data.split(b"\n")
    cut = lines.pop()  # b"" after the last newline; else a line cut short
    if not lines:
        return None, [], True  # only part of the header: the write was interrupted
    head = _header_of(path, lines[0])
    text = _text_columns(head)
    rows, seen, dropped = [], {}, bool(cut)

    def drop(n: int, why: str, again: str = "its run runs again") -> None:
        nonlocal dropped
        dropped = True
        if warn:
            print(f"warning: {path}: line {n} dropped ({one_line(why)}); {again}", file=sys.stderr)

    # The last line without its end of line: cut short by an interruption (dropped), or
    # complete with its end of line lost in an editor (kept; the rewrite ends it).
    body = [*lines[1:], cut] if cut else lines[1:]
    for n, line in enumerate(body, start=2):
        line = line.rstrip(b"\r")
        if not line.strip():
            dropped = True  # a blank line: nothing to say, the rewrite removes it
            continue
        try:
            cells = next(csv.reader([line.decode("utf-8")]))
            why = _why_not(cells, head, text)
        except UnicodeDecodeError as error:
            why = f"not UTF-8 text: {error.reason} at byte {error.start}"
        except csv.Error as error:
            why = f"not CSV: {error}"
        if why is not None and cut and n == len(body) + 1:
            why = "cut short: no end of line, the study was stopped while writing it"
        if why is not None:
            drop(n, why)
        elif cells[0] in seen:
            first = f"a second row for run {cells[0]}, first on line {seen[cells[0]]}"
            drop(n, first, "the first is kept")
        else:
            seen[cells[0]] = n
            rows.append(dict(zip(head, cells, strict=True)))
    return head, rows, dropped


def decoded(row: dict[str, str], label_columns: list[str]) -> dict:
    """A table row with its values back as numbers (labels, status, message as text)."""
    text = {*label_columns, "run_id", "status", "message"}
    return {k: v if k in text else _value(v) for k, v in row.items()}


def write_table(path: Path, head: list[str], rows: list[dict]) -> None:
    from contour_tracking.diagrams.outputs import atomic_write

    def write(tmp: Path):
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=head)
            writer.writeheader()
            writer.writerows(rows)

    atomic_write(path, write)


class ResultsWriter:
    """Appends one row at a time to results.csv, each on disk before the call returns."""

    def __init__(self, path: Path, head: list[str]):
        new = not path.is_file() or path.stat().st_size == 0
        self._file = open(path, "a", newline="", encoding="utf-8")  # noqa: SIM115 (close())
        self._writer = csv.writer(self._file)
        self._header = head
        self._text = _text_columns(head)
        if new:
            self._append(head)

    def _append(self, cells: list[str]) -> None:
        self._writer.writerow(cells)
        self._file.flush()
        os.fsync(self._file.fileno())

    def _cell(self, name: str, value) -> str:
        if value is None:
            return ""
        if name in self._text:
            return text_cell(value)
        return json.dumps(value)  # a value, text included, reads back as it left

    def write(self, job, row: dict) -> None:
        """The row of `job` (a runner.Job: its key, labels and scenarios name it)."""
        values = {
            **row,
            "run_id": job.key,
            **dict(job.labels),
            "message": one_line(row.get("message")),
            "scenarios": json.dumps([[n, list(o)] for n, o in job.specs]),
        }
        self._append([self._cell(name, values.get(name)) for name in self._header])

    def close(self) -> None:
        self._file.close()
