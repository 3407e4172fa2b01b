"""Writing a run's folder: logs, metrics, scenario, diagram picture. Files appear whole.

Every file is written to a temporary name in the same folder and renamed into place, so
an interrupted run never leaves a file that looks complete. A whole folder appears whole
too (RunFolder): a run writes a staging folder beside it, which then replaces the folder,
so a folder never mixes two runs' files. metrics.json is written last (finish_run) and
lists every other file of the run with its checksum (verify_run_folder checks them).
"""

import contextlib
import dataclasses
import errno
import fcntl
import hashlib
import json
import os
import re
import secrets
import shutil
import signal
import subprocess
import tempfile
from fnmatch import fnmatchcase
from importlib.metadata import version
from pathlib import Path

from contour_tracking.diagrams.build import SimulationResult
from contour_tracking.diagrams.log_schema import write_log
from contour_tracking.diagrams.metrics import WALL_TIME, compute_metrics, metrics_row
from contour_tracking.diagrams.scenario import Scenario, scenario_to_yaml

# Exit codes of the `contour` commands: bad input, and a run that diverged (its logs kept).
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # the shell's code for Ctrl-C


_UMASK = os.umask(0o022)
os.umask(_UMASK)  # read the process umask (setting it is the only way) and restore it


def atomic_write(path: Path, write) -> Path:
    """Calls write(temporary_path), then renames the temporary file to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def provenance() -> dict:
    """Versions that let a folder's figures be regenerated from the folder alone."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {
        "project_version": version("contour-tracking"),
        "git_commit": commit,
        "drake_version": version("drake"),
    }


LOGGED_SIGNALS = "logged_signals"  # the Multiplexer that bundles the logged signals (build)


def _logger_input_names(bundle, logged_names) -> list:
    """A name (or None) for each input of the logger bundle: `logged_names` one per
    input, or a mapping name → rows (a slice, or anything with `.rows`: BuiltDiagram.
    layout), each input named by the signals whose rows start in it ("gamma, gains")."""
    from collections.abc import Mapping
    from itertools import accumulate

    count = bundle.num_input_ports()
    if logged_names is None:
        return [None] * count
    if not isinstance(logged_names, Mapping):
        names = list(logged_names)
        if len(names) != count:
            raise ValueError(
                f"{len(names)} logged names for the {count} inputs of {LOGGED_SIGNALS}: pass "
                "one per input, or BuiltDiagram.layout (names by rows)"
            )
        return names
    offsets = list(accumulate((bundle.get_input_port(i).size() for i in range(count)), initial=0))
    rows = {name: getattr(v, "rows", v) for name, v in logged_names.items()}
    names = [[] for _ in range(count)]
    for name in sorted(rows, key=lambda n: rows[n].start):
        for i in range(count):
            if offsets[i] <= rows[name].start < offsets[i + 1]:
                names[i].append(name)
    return [", ".join(n) or None for n in names]


def diagram_dot(diagram, logged_names=None) -> str:
    """Graphviz DOT of `diagram`'s subsystems (not expanded), each with only its
    connected ports, and the connections between them.

    Drake's GetGraphvizString() draws every port (a MultibodyPlant's dozens) and names
    the logger bundle's inputs u0, u1, ...; here the bundle (LOGGED_SIGNALS) names each
    input by `logged_names` (see _logger_input_names; without them, by the output port
    that feeds it, "wall.normal_contact_force").
    """
    from html import escape

    from pydrake.systems.framework import InputPortIndex, OutputPortIndex

    systems = list(diagram.GetSystems())
    ids = {system.get_name(): f"s{k}" for k, system in enumerate(systems)}
    order = {system.get_name(): k for k, system in enumerate(systems)}
    # edges: (sort key, tail, head); inputs, outputs: (system name, port index) connected
    edges, inputs, outputs = [], set(), set()
    sources = {}  # (system name, input index) → "source.port"
    for (dst, i), (src, o) in diagram.connection_map().items():
        d, s = dst.get_name(), src.get_name()
        inputs.add((d, int(i)))
        outputs.add((s, int(o)))
        sources[(d, int(i))] = f"{s}.{src.get_output_port(int(o)).get_name()}"
        key = (order[s], int(o), order[d], int(i))
        edges.append((key, f"{ids[s]}:y{int(o)}:e", f"{ids[d]}:u{int(i)}:w"))
    exported = []  # the diagram's own ports, as plain nodes
    for k in range(diagram.num_input_ports()):
        node = f"in{k}"
        exported.append((node, diagram.get_input_port(k).get_name()))
        for dst, i in diagram.GetInputPortLocators(InputPortIndex(k)):
            inputs.add((dst.get_name(), int(i)))
            key = (-1, k, order[dst.get_name()], int(i))
            edges.append((key, node, f"{ids[dst.get_name()]}:u{int(i)}:w"))
    for k in range(diagram.num_output_ports()):
        node = f"out{k}"
        exported.append((node, diagram.get_output_port(k).get_name()))
        src, o = diagram.get_output_port_locator(OutputPortIndex(k))
        outputs.add((src.get_name(), int(o)))
        key = (order[src.get_name()], int(o), len(systems), k)
        edges.append((key, f"{ids[src.get_name()]}:y{int(o)}:e", node))

    lines = [
        "digraph diagram {",
        "rankdir=LR;",
        'node [shape=plaintext, fontname="Helvetica", fontsize=10];',
        f'label="{escape(diagram.get_name())}"; labelloc=t;',
    ]
    for system in systems:
        name = system.get_name()
        ins = [i for i in range(system.num_input_ports()) if (name, i) in inputs]
        outs = [o for o in range(system.num_output_ports()) if (name, o) in outputs]
        in_names = [system.get_input_port(i).get_name() for i in ins]
        if name == LOGGED_SIGNALS:
            given = _logger_input_names(system, logged_names)
            in_names = [given[i] or sources[(name, i)] for i in ins]
        kind = type(system).__name__.split("_[")[0]
        rows = [
            '<TR><TD COLSPAN="2" BGCOLOR="lightgrey">'
            f'<B>{escape(name)}</B><BR/><FONT POINT-SIZE="8">{escape(kind)}</FONT></TD></TR>'
        ]
        for r in range(max(len(ins), len(outs))):
            left = (
                f'<TD PORT="u{ins[r]}" ALIGN="LEFT">{escape(in_names[r])}</TD>'
                if r < len(ins)
                else '<TD BORDER="0"></TD>'
            )
            right = (
                f'<TD PORT="y{outs[r]}" ALIGN="RIGHT">'
                f"{escape(system.get_output_port(outs[r]).get_name())}</TD>"
                if r < len(outs)
                else '<TD BORDER="0"></TD>'
            )
            rows.append(f"<TR>{left}{right}</TR>")
        table = '<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="3">'
        lines.append(f"{ids[name]} [label=<{table}{''.join(rows)}</TABLE>>];")
    for node, port in exported:
        lines.append(f'{node} [shape=box, style=rounded, label="{escape(port)}"];')
    # Sorted: connection_map's order is the systems' addresses, not the same every run.
    lines += [f"{tail} -> {head};" for _, tail, head in sorted(edges)]
    return "\n".join(lines) + "\n}\n"


def write_diagram_picture(diagram, out_dir: Path, logged_names=None) -> list[Path]:
    """diagram.dot, and diagram.svg when Graphviz's `dot` is installed.

    `diagram` is the built Drake Diagram, drawn by diagram_dot: only connected ports, the
    logger bundle's inputs named by `logged_names` (BuiltDiagram.layout, or one name per
    input). DOT text (Drake's GetGraphvizString(), the old call) is written as given.
    """
    dot_text = diagram if isinstance(diagram, str) else diagram_dot(diagram, logged_names)
    written = [atomic_write_text(out_dir / "diagram.dot", dot_text)]
    if shutil.which("dot"):
        svg = subprocess.run(
            ["dot", "-Tsvg"], input=dot_text, capture_output=True, text=True, check=True
        ).stdout
        written.append(atomic_write_text(out_dir / "diagram.svg", svg))
    return written


# ---------------------------------------------------------------------------------------
# A run's files, and metrics.json's manifest of them

METRICS_FILE = "metrics.json"
# What a run writes in its folder, and `contour export` beside it (fnmatch patterns): the
# files --overwrite replaces; any other file in a folder is not a run's and is kept.
RUN_FILES = (
    *("log.npz", METRICS_FILE, "scenario.yaml", "diagram.*", "fig_*", "replay.html"),
    *("log.csv", "log.mat"),
)
# Written from log.npz after the run (`contour export`), so not in the run's manifest.
DERIVED_FILES = ("log.csv", "log.mat")


def is_run_file(name: str) -> bool:
    """A file RUN_FILES names, or an atomic write's leftover of one (.log.npz.x1y2.npz)."""
    return any(fnmatchcase(name, p) or fnmatchcase(name, f".{p}.*") for p in RUN_FILES)


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _manifest(folder: Path) -> dict[str, str]:
    """name → sha256 of every file of the folder but metrics.json, the derived exports
    (DERIVED_FILES) and hidden files (an atomic write's temporary file)."""
    return {
        path.name: _sha256(path)
        for path in sorted(folder.iterdir())
        if path.is_file()
        and path.name != METRICS_FILE
        and path.name not in DERIVED_FILES
        and not path.name.startswith(".")
    }


def run_metrics(result: SimulationResult) -> dict:
    """metrics.json's contents for `result` (without the file list finish_run adds).
    `row` is the run's row as every study's table names it (diagrams.metrics.ROW)."""
    metrics = compute_metrics(
        result.logs, diverged=result.diverged is not None, torque_limits=result.torque_limits
    )
    simulated = float(result.logs["t"][-1]) if result.logs["t"].size else 0.0
    metrics.update(
        complete=result.complete,
        diverged=None if result.diverged is None else str(result.diverged),
        interrupted=result.interrupted,
        simulated_time=simulated,
        wall_clock_time=result.wall_time,
        real_time_factor=simulated / result.wall_time if result.wall_time > 0 else None,
        provenance=provenance(),
        row={**metrics_row(metrics), WALL_TIME: result.wall_time},
    )
    return metrics


def write_run_logs(result: SimulationResult, scenario: Scenario, folder: Path) -> dict:
    """A run's first files, log.npz and scenario.yaml; returns its metrics, which
    finish_run writes once every other file of the run is written."""
    folder = Path(folder)
    atomic_write(folder / "log.npz", lambda tmp: write_log(tmp, result.logs))
    ran = dict(result.controller) or {"name": "unknown", "rebuildable": False}
    text = scenario_to_yaml(scenario)
    if ran["rebuildable"]:
        ran["parameters"] = dataclasses.asdict(scenario.controller)
    else:  # the file's own controller did not run: say so where a rerun would read it
        text = f"# {not_rebuildable(ran)}\n{text}"
    atomic_write_text(folder / "scenario.yaml", text)
    return {**run_metrics(result), "controller": ran}


def not_rebuildable(controller: dict) -> str:
    """The one line a folder whose controller cannot be rebuilt carries."""
    return (
        f"the controller that ran is {controller['name']}, given to build_diagram; this "
        "scenario's `controller` did not run, and this folder cannot rebuild the run"
    )


def finish_run(folder: Path, metrics: dict) -> dict:
    """Writes metrics.json, the run's last file: `metrics` with `files`, the sha256 of
    every other file now in `folder` (but the derived exports, DERIVED_FILES), so that
    verify_run_folder can tell a file of this run from another's. Call it when every
    file of the run is written; returns the metrics as written. `complete` stays the
    run's own (False for a diverged or interrupted run); missing, it is False."""
    folder = Path(folder)
    metrics = {k: v for k, v in metrics.items() if k != "files"}
    metrics["complete"] = bool(metrics.get("complete", False))
    metrics["files"] = _manifest(folder)
    atomic_write_text(folder / METRICS_FILE, json.dumps(metrics, indent=2) + "\n")
    return metrics


def write_run(result: SimulationResult, scenario: Scenario, out_dir: Path) -> dict:
    """log.npz, scenario.yaml, then metrics.json (finish_run) into `out_dir`, a
    RunFolder's staging folder; returns the metrics. A run that writes more (figures,
    replay, diagram) calls write_run_logs, writes them, then finish_run."""
    return finish_run(out_dir, write_run_logs(result, scenario, out_dir))


def write_run_folder(result: SimulationResult, scenario: Scenario, out_dir: Path) -> dict:
    """A study's run in its own folder (an ablation's variant, a benchmark's
    runs/<case>/<controller>): write_run through a RunFolder, so the folder is replaced
    whole, as `contour run` replaces its own. A previous run's files there go, what is
    not a run's stays (overwrite); a worker killed meanwhile leaves the folder as it was.
    Returns the metrics as written."""
    with RunFolder(out_dir, overwrite=True) as staging:
        return write_run(result, scenario, staging)


def read_metrics(folder: Path) -> dict:
    """A run folder's metrics.json."""
    return json.loads((Path(folder) / METRICS_FILE).read_text())


def run_manifest(folder: Path) -> dict[str, str] | None:
    """metrics.json's `files` (finish_run), or None: no metrics.json, or one written
    before run folders listed their files."""
    try:
        files = read_metrics(folder).get("files")
    except (OSError, ValueError, AttributeError):
        return None
    return files if isinstance(files, dict) else None


def verify_run_folder(folder: Path) -> list[str]:
    """What makes `folder` not one whole run, one line each (none: it is): metrics.json
    missing or without its file list (written before finish_run existed), a listed file
    missing or not the run's (its sha256 differs), a run's file that is not listed (a
    figure of another run, an atomic write's leftover), an export (log.csv, log.mat)
    older than log.npz. Files that are not a run's by name (RUN_FILES: notes.txt) are
    not looked at: --overwrite keeps them. metrics.json's `complete` is not checked: an
    interrupted run's folder is whole, and says it is not complete."""
    folder = Path(folder)
    try:
        metrics = read_metrics(folder)
    except FileNotFoundError:
        return [f"{METRICS_FILE}: missing, not a finished run's folder"]
    except (OSError, ValueError) as error:
        return [f"{METRICS_FILE}: unreadable ({error})"]
    files = metrics.get("files") if isinstance(metrics, dict) else None
    if not isinstance(files, dict):
        return [f"{METRICS_FILE}: no file list (written before run folders listed their files)"]
    problems = []
    for name, digest in files.items():
        path = folder / name
        if not path.is_file():
            problems.append(f"{name}: listed in {METRICS_FILE} but missing")
        elif _sha256(path) != digest:
            problems.append(f"{name}: not the run's (its sha256 differs from {METRICS_FILE}'s)")
    log = folder / "log.npz"
    for path in sorted(folder.iterdir()):
        name = path.name
        if not path.is_file() or name == METRICS_FILE or name in files or not is_run_file(name):
            continue
        if name in DERIVED_FILES:
            if log.is_file() and path.stat().st_mtime < log.stat().st_mtime:
                problems.append(f"{name}: older than log.npz, an export of another run's log")
            continue
        problems.append(f"{name}: not listed in {METRICS_FILE}, not this run's")
    return problems


# ---------------------------------------------------------------------------------------
# Names from user files that become folder names or labels

_PLAIN_NAME = re.compile(r"[A-Za-z0-9_-][A-Za-z0-9._-]*")


def plain_name(
    name,
    where: str,
    error: type[Exception] | None = None,
    seen: dict | None = None,
    taken: dict[str, str] | None = None,
) -> str:
    """`name` if it can be a folder name under --out: not empty, only letters, digits,
    '.', '_', '-' (so no '/', '\\\\', NUL, nor an absolute path), not starting with '.'
    and without '..'. Otherwise raises `error` (default OutputError) in one line naming
    `where`, the file's field ("ablations/x.yaml: variants").

    `seen`, one dict for the names of one folder or column (filled by these calls), also
    refuses a name that differs from one before it only in case ("Stiff", "stiff"): on a
    case-insensitive filesystem (macOS, Windows) the two would be one folder.

    `taken`, what the study itself writes in that folder (name → what it is:
    "results.csv" → "its results table"), refuses those names, case aside: the two would
    share a path."""
    fail = error or OutputError
    if not isinstance(name, str) or not _PLAIN_NAME.fullmatch(name) or ".." in name:
        raise fail(f"{where}: {name!r} is not a plain name (letters, digits, '.', '_', '-')")
    for own, what in (taken or {}).items():
        if name.casefold() == own.casefold():
            raise fail(
                f"{where}: {name!r} would share a path with the study's own {own} in its "
                f"output folder ({what}); rename it"
            )
    if seen is not None:
        twin = seen.setdefault(name.casefold(), name)
        if twin != name:
            raise fail(
                f"{where}: {twin!r} and {name!r} differ only in case (one folder on a "
                "case-insensitive filesystem, as macOS's and Windows' are); rename one"
            )
    return name


# ---------------------------------------------------------------------------------------
# A run's folder, replaced whole


class OutputError(ValueError):
    """An output folder that cannot take a run: one line, starting with the folder."""


class KeptInterrupt(KeyboardInterrupt):
    """Ctrl-C or SIGTERM after part of the work was kept; its message, the one line the
    CLI prints, says which part (a run's folder, the rows of a study's table)."""


def listed(names, most: int = 4) -> str:
    """At most `most` of `names`, then how many are left out: "a, b, c, d and 3 more"."""
    names = [str(n) for n in names]
    more = f" and {len(names) - most} more" if len(names) > most else ""
    return ", ".join(names[:most]) + more


class KeptSoFar:
    """The outputs a command writes one after another, each whole (atomic_write, a
    RunFolder), for the one line a Ctrl-C or SIGTERM among them prints: inside the
    `with`, a KeyboardInterrupt (not a KeptInterrupt, which says already) becomes a
    KeptInterrupt naming what is written (`written`, then each done()) and what is not,
    which is as it was before.

        kept = KeptSoFar([out / "sweep.png"], written=[f"{table} (all 8 rows)"])
        with kept:
            kept.done(write_plot(rows, sweep, out / "sweep.png"))
    """

    def __init__(self, outputs, written=(), then: str = ""):
        self.todo = [str(p) for p in outputs]
        self.written = [str(p) for p in written]
        self.then = then  # what to do about the rest ("the same command writes it")

    def done(self, path):
        """Marks `path`, one of the outputs, written; returns it."""
        self.todo.remove(str(path))
        self.written.append(str(path))
        return path

    def message(self) -> str:
        text = f"interrupted: written: {listed(self.written, 6) or 'nothing'}"
        if self.todo:
            text += f"; not written (as it was before): {listed(self.todo, 6)}"
            text += f"; {self.then}" if self.then else ""
        return text

    def __enter__(self) -> "KeptSoFar":
        return self

    def __exit__(self, kind, error, traceback) -> bool:
        said = kind is not None and issubclass(kind, KeptInterrupt)
        if kind is not None and issubclass(kind, KeyboardInterrupt) and not said:
            raise KeptInterrupt(self.message()) from None
        return False


def check_out_dir(out_dir: Path, overwrite: bool = False) -> None:
    """Refuses (OutputError) an `out_dir` that cannot take a run: a file, or a folder
    that holds anything unless `overwrite` (then a previous run's files are replaced and
    the rest, not a run's by name (RUN_FILES), is kept). A missing folder is fine."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir}: is a file, not a folder")
    if out_dir.is_dir() and not overwrite:
        held = sorted(p.name for p in out_dir.iterdir())
        if held:
            raise OutputError(
                f"{out_dir}: not empty ({listed(held)}); give --overwrite to replace a previous "
                "run's files there, or another --out"
            )


RENAME_EXCHANGE = 2  # renameat2's flag (linux/fs.h)


def _exchange(a: Path, b: Path) -> bool:
    """Swaps two paths in one step (Linux renameat2 RENAME_EXCHANGE); False where the
    system or the filesystem cannot."""
    import ctypes

    try:
        renameat2 = ctypes.CDLL(None, use_errno=True).renameat2
    except (AttributeError, OSError):
        return False
    at_fdcwd = -100
    done = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), RENAME_EXCHANGE)
    if done == 0:
        return True
    code = ctypes.get_errno()
    if code in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(code, os.strerror(code), str(a), None, str(b))


class RunFolder:
    """A run's folder, written aside and then put in place whole:

        folder = RunFolder(out_dir, overwrite=overwrite)
        with folder as staging:
            metrics = write_run_logs(result, scenario, staging)
            ...  # figures, replay, diagram into `staging`
            finish_run(staging, metrics)  # metrics.json last

    On entry: an exclusive lock on `.<name>.lock` beside `out_dir` (fcntl.flock, not
    waiting: a second writer of the folder is refused with an OutputError), the
    folder's check (check_out_dir, under the lock), and a fresh staging folder beside
    it, `.<name>.partial-<pid>-<random>` (the same filesystem, so a rename moves it);
    stale ones of a killed writer (the lock says none is alive) are removed.

    On a clean exit the staging folder replaces `out_dir`: the files of `out_dir` that
    are not a run's (RUN_FILES, as --overwrite always kept) are moved into it, then on
    Linux one renameat2(RENAME_EXCHANGE) swaps the two folders, so `out_dir` is at every
    moment either the old folder or the new one, whole; elsewhere (or on a filesystem
    without it) the old folder is renamed aside and the new one renamed into place, so
    for an instant there is no `out_dir` but never a mixed one. The old folder is then
    removed. SIGINT and SIGTERM wait until the swap is done.

    On an exception (KeyboardInterrupt too) the staging folder is removed and `out_dir`
    is left as it was, unless the caller called keep_incomplete() (an interrupted run
    keeps its logs): then it is promoted as above with metrics.json's `complete` false
    (metrics.json written, or rewritten, by finish_run). The lock is released in both
    cases. `copy_existing` starts the staging folder as a copy of `out_dir`'s run files
    (`contour figures`: redraw a run's figures, then finish_run again).
    """

    def __init__(self, out_dir: Path, overwrite: bool = False, copy_existing: bool = False):
        self.given = Path(out_dir)  # as the user wrote it: the messages'
        path = Path(os.path.abspath(out_dir))
        self.path = path.resolve() if path.is_symlink() else path  # a link stays one
        self.overwrite = overwrite
        self.copy_existing = copy_existing
        self.staging: Path | None = None
        self.keep = False
        self._entered = False
        self._lock_fd: int | None = None

    @property
    def lock_path(self) -> Path:
        return self.path.parent / f".{self.path.name}.lock"

    def keep_incomplete(self) -> None:
        """On an exception, promote the staging folder (metrics.json: complete false)
        instead of removing it."""
        self.keep = True

    # -- entering

    def __enter__(self) -> Path:
        """The staging folder (open() if not yet opened)."""
        if self._entered:
            raise RuntimeError(f"{self.given}: RunFolder entered twice")
        self._entered = True
        return self.staging if self.staging is not None else self.open()

    def open(self) -> Path:
        """Locks, checks and makes the staging folder now, before the `with` (a command
        that reports a refusal its own way before simulating); returns the staging
        folder. The `with` that follows promotes or removes it."""
        if self.staging is not None:
            return self.staging
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputError(
                f"{self.given}: cannot make the folder: {error.strerror or error}"
            ) from None
        self._lock()
        try:
            check_out_dir(self.path, self.overwrite)
            self._refuse_the_current_folder()
            self._remove_stale()
            try:
                staging = tempfile.mkdtemp(
                    dir=self.path.parent, prefix=f".{self.path.name}.partial-{os.getpid()}-"
                )
            except OSError as error:
                raise OutputError(
                    f"{self.given}: cannot write beside it in {self.path.parent} "
                    f"({error.strerror or error}); a run is written there, then moved"
                ) from None
            self.staging = Path(staging)
            mode = self.path.stat().st_mode & 0o7777 if self.path.is_dir() else 0o777 & ~_UMASK
            os.chmod(self.staging, mode)  # mkdtemp makes 0700
            if self.copy_existing and self.path.is_dir():
                for entry in self.path.iterdir():
                    if entry.is_file() and is_run_file(entry.name):
                        shutil.copy2(entry, self.staging / entry.name)
        except BaseException:
            if self.staging is not None:
                shutil.rmtree(self.staging, ignore_errors=True)
                self.staging = None
            self._unlock()
            raise
        return self.staging

    def _lock(self) -> None:
        """Takes `.<name>.lock` beside the folder or refuses; the file is removed on
        release, so the lock held is checked to be the file now at that path."""
        while True:
            try:
                fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o666)
            except OSError as error:
                raise OutputError(
                    f"{self.given}: cannot make its lock {self.lock_path}: "
                    f"{error.strerror or error}"
                ) from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.read(fd, 32).decode(errors="replace").strip()
                os.close(fd)
                by = f" (process {holder})" if holder.isdigit() else ""
                raise OutputError(
                    f"{self.given}: another run is writing this folder{by}, it holds "
                    f"{self.lock_path}; wait for it to end, or write another folder"
                ) from None
            try:
                current = os.stat(self.lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                current = False
            if current:
                os.ftruncate(fd, 0)
                os.write(fd, f"{os.getpid()}\n".encode())
                self._lock_fd = fd
                return
            os.close(fd)  # its holder removed it as we opened it: take the new one

    def _unlock(self) -> None:
        if self._lock_fd is None:
            return
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.lock_path)  # while held: a waiter's check sees it gone
        os.close(self._lock_fd)
        self._lock_fd = None

    def _refuse_the_current_folder(self) -> None:
        if self.path.is_dir() and os.path.samefile(self.path, os.getcwd()):
            raise OutputError(
                f"{self.given}: is the current folder; a run replaces its folder whole, "
                "which would leave this shell in a removed folder: give a folder in it"
            )

    def _stale(self, entry: str) -> bool:
        name = re.escape(self.path.name)
        return re.fullmatch(rf"\.{name}\.(partial|old)-\d+-[a-z0-9_]{{8}}", entry) is not None

    def _remove_stale(self) -> None:
        """Staging and old folders of this name left by a killed writer: under the
        lock, no live writer has any."""
        for entry in os.listdir(self.path.parent):
            if self._stale(entry):
                shutil.rmtree(self.path.parent / entry, ignore_errors=True)

    # -- leaving

    def __exit__(self, kind, error, traceback) -> bool:
        try:
            if kind is None:
                self._promote()
            elif self.keep:
                self._mark_incomplete(error)
                self._promote()
            else:
                shutil.rmtree(self.staging, ignore_errors=True)
        finally:
            if self.staging is not None and self.staging.exists():
                shutil.rmtree(self.staging, ignore_errors=True)  # a promotion that failed
            self._unlock()
        return False

    def _mark_incomplete(self, error: BaseException | None) -> None:
        """metrics.json says the run is not complete (written from nothing when the run
        stopped before its metrics), and lists the files the run has written."""
        try:
            metrics = read_metrics(self.staging)
        except (OSError, ValueError):
            metrics = {"provenance": provenance()}
        metrics.setdefault("interrupted", isinstance(error, KeyboardInterrupt))
        finish_run(self.staging, {**metrics, "complete": False})

    def _promote(self) -> None:
        blocked = {signal.SIGINT, signal.SIGTERM}
        masking = hasattr(signal, "pthread_sigmask")
        if masking:
            previous = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
        try:
            self._swap()
        finally:
            if masking:
                signal.pthread_sigmask(signal.SIG_SETMASK, previous)

    def _swap(self) -> None:
        staging, path = self.staging, self.path
        if not path.is_dir():
            os.rename(staging, path)  # replaces an empty folder made meanwhile, too
            self.staging = None
            return
        kept = [  # not a run's: --overwrite keeps them (check_out_dir)
            entry.name
            for entry in path.iterdir()
            if not is_run_file(entry.name) and not (staging / entry.name).exists()
        ]
        moved = []
        try:
            for name in kept:
                os.rename(path / name, staging / name)
                moved.append(name)
            if _exchange(staging, path):
                old = staging  # the old folder is now at the staging path
            else:
                old = path.parent / f".{path.name}.old-{os.getpid()}-{secrets.token_hex(4)}"
                os.rename(path, old)
                try:
                    os.rename(staging, path)
                except OSError:
                    os.rename(old, path)  # put the old folder back
                    raise
        except OSError:
            for name in moved:  # back where they were, before the staging folder goes
                os.rename(staging / name, path / name)
            raise
        self.staging = None
        shutil.rmtree(old, ignore_errors=True)
