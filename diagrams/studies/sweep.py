"""Parameter sweeps: many runs of one scenario over a grid or a random sample of fields.

A sweep file (YAML, e.g. `sweeps/fuzzy_advantage.yaml`) names a scenario, overrides
common to every run, the variants to compare (each a list of overrides), and either a
`grid` (field path → values; every combination) or a `random` sample (field path →
[low, high]; `samples` points from `seed`, log-uniform for the fields in `log_scale`):

    scenario: thesis_ch4
    common: ["duration=10"]
    variants:
      constant: ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"]
      fuzzy: ["feedforward=!FuzzyTunerParameters {}"]
    grid:
      wall.k_wall: [1e4, 1e5, 1e6]
      friction.Fc1: [0, 0.5, 2]
    plot: {x: wall.k_wall, y: force_rms_error, log_x: true}

A run is one variant at one point; its overrides are `common`, then the variant's, then
the point's (so a point can set a field the variant also sets). Its id is a hash of the
scenario, the variant's name and that override list, so a rerun recognises it; OUT keeps
the scenario with every field (scenario.yaml), and a rerun into a folder made with a
different one (an edited scenario file, a changed default) is refused.

`run_sweep` sends plain strings (scenario, overrides) to worker processes and gets plain
numbers back (`run_one`: status, message, metrics; no logs), and appends one row per
finished run to OUT/results.csv, flushed to disk before the next, so an interrupted
sweep loses nothing and a rerun runs only what the table lacks. A run that diverges
("diverged") or raises ("failed") is a row with its message; the sweep goes on. Rows
marked "failed" count as done on a rerun unless `retry_failed` (a failure is usually
deterministic, e.g. an invalid value; a worker killed from outside is not, hence the
option). By default runs go to a local process pool; `scheduler="tcp://HOST:PORT"` or
`"local:N"` sends them to Dask distributed (the optional `dask` extra) instead.
"""

import contextlib
import csv
import hashlib
import io
import itertools
import json
import math
import os
import sys
import textwrap
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from diagrams.metrics import STATUSES as RUN_STATUSES
from diagrams.scenario import ScenarioError, load_scenario, scenario_to_yaml
from diagrams.typed_yaml import typed_from_yaml

RESULTS = "results.csv"
FIGURE = "sweep.png"
SWEEP_COPY = "sweep.yaml"
BASE_SCENARIO = "scenario.yaml"  # the scenario before overrides, every field

# A run's status: diagrams.metrics.STATUSES (ok, never_touched, lost_contact, diverged),
# or failed (it raised before it had logs).
STATUSES = (*RUN_STATUSES, "failed")
METRICS = (
    "first_contact_time",  # s
    "lift_offs",  # after first contact
    "time_off_wall",  # s, after first contact
    "bouncing_end_time",  # s, the landing that ends the first-contact bouncing
    "impact_peak_force",  # N, largest F_N from first contact to the statistics window
    "force_rms_error",  # N, RMS of F_ref − F_N over the metrics window
    "force_min",  # N, F_N over the window
    "force_max",  # N
    "tangential_rms_error",  # m, RMS of the tangential position error over the window
    "tangential_min",  # m
    "tangential_max",  # m
    "wall_time",  # s, simulation only (SimulationResult.wall_time)
    "run_time",  # s, the whole run in its worker: load, build, simulate, metrics
)

# Units and readable names for axis labels; a field not listed is labelled by its path.
FIELD_LABELS = {
    "wall.k_wall": ("wall stiffness k_wall", "N/m"),
    "wall.k_b_wall": ("wall damping k_b_wall", "N·s/m"),
    "friction.Fc1": ("base-joint Coulomb friction Fc1", "N·m"),
    "friction.Fc2": ("elbow Coulomb friction Fc2", "N·m"),
    "friction.velocity_scale": ("friction velocity scale", "rad/s"),
    "references.normal_force": ("force reference", "N"),
    "references.cruise_speed": ("reference speed", "m/s"),
    "references.distance": ("distance along the wall", "m"),
    "duration": ("duration", "s"),
}
METRIC_LABELS = {
    "first_contact_time": ("first contact", "s"),
    "lift_offs": ("lift-offs after first contact", ""),
    "time_off_wall": ("time off the wall after first contact", "s"),
    "bouncing_end_time": ("end of the first-contact bouncing", "s"),
    "impact_peak_force": ("impact peak force", "N"),
    "force_rms_error": ("RMS normal-force error F_ref − F_N", "N"),
    "force_min": ("minimum normal force", "N"),
    "force_max": ("maximum normal force", "N"),
    "tangential_rms_error": ("RMS tangential position error", "m"),
    "tangential_min": ("minimum tangential position error", "m"),
    "tangential_max": ("maximum tangential position error", "m"),
    "wall_time": ("simulation wall time", "s"),
    "run_time": ("run time in the worker", "s"),
}


@dataclass
class PlotSpec:
    """What sweep.png shows: `y` (a metric column) against `x` (a swept field)."""

    x: str = ""  # a swept field; default: the first one
    y: str = "force_rms_error"  # one of METRICS
    log_x: bool = False
    log_y: bool = False


@dataclass
class Sweep:
    """A sweep file. Exactly one of `grid` and `random` is given."""

    scenario: str = ""  # a scenario name (e.g. thesis_ch4) or a YAML file
    common: list[str] = field(default_factory=list)  # overrides for every run
    variants: dict[str, list[str]] = field(default_factory=dict)  # name → overrides
    grid: dict[str, list[float]] = field(default_factory=dict)  # field → values
    random: dict[str, list[float]] = field(default_factory=dict)  # field → [low, high]
    samples: int = 0  # random points (each run for every variant)
    seed: int = 0
    log_scale: list[str] = field(default_factory=list)  # random fields sampled log-uniformly
    plot: PlotSpec = field(default_factory=PlotSpec)


class SweepError(ScenarioError):
    """A sweep that cannot be run, with the file and the offending field in the message."""


@dataclass(frozen=True)
class Run:
    """One variant at one point: what a worker needs (scenario + overrides) and its id."""

    run_id: str
    variant: str
    point: tuple[tuple[str, str], ...]  # (field, value as written in the override)
    overrides: tuple[str, ...]


# ---------------------------------------------------------------------------------------
# The sweep file


def _check_meaning(sweep: Sweep) -> None:
    """What the types cannot say: one of grid/random, ranges, the plot's fields."""
    if not sweep.scenario:
        raise SweepError("scenario: missing; a scenario name (e.g. thesis_ch4) or a YAML file")
    if bool(sweep.grid) == bool(sweep.random):
        raise SweepError("grid, random: give exactly one of them")
    for name, values in sweep.grid.items():
        if not values:
            raise SweepError(f"grid.{name}: no values")
        texts = [value_text(v) for v in values]
        repeated = sorted({t for t in texts if texts.count(t) > 1})
        if repeated:
            raise SweepError(f"grid.{name}: repeated value(s) {', '.join(repeated)}")
    for name, bounds in sweep.random.items():
        if len(bounds) != 2 or not bounds[0] < bounds[1]:
            raise SweepError(f"random.{name}: expected [low, high] with low < high, got {bounds}")
        if name in sweep.log_scale and bounds[0] <= 0:
            raise SweepError(f"random.{name}: log_scale needs low > 0, got {bounds[0]}")
    if sweep.random and sweep.samples < 1:
        raise SweepError(f"samples: a random sweep needs samples >= 1, got {sweep.samples}")
    for i, name in enumerate(sweep.log_scale):
        if name not in sweep.random:
            raise SweepError(f"log_scale[{i}]: {name!r} is not a field of `random`")
    fields = swept_fields(sweep)
    if sweep.plot.x and sweep.plot.x not in fields:
        raise SweepError(f"plot.x: {sweep.plot.x!r} is not swept; swept: {', '.join(fields)}")
    if sweep.plot.y not in METRICS:
        raise SweepError(f"plot.y: {sweep.plot.y!r} is not a metric; one of {', '.join(METRICS)}")
    if "" in sweep.variants:
        raise SweepError("variants: a variant needs a non-empty name")


def check_scenarios(sweep: Sweep) -> None:
    """Load the scenario with `common`, each variant and each swept field at its first
    value, so that a misspelt path fails now, naming where it is, not in every run."""

    def load(overrides, where):
        try:
            load_scenario(sweep.scenario, overrides)
        except ScenarioError as error:
            raise SweepError(f"{where}: {error}") from None

    load(sweep.common, "common" if sweep.common else "scenario")
    first = {name: values[0] for name, values in (sweep.grid or sweep.random).items()}
    kind = "grid" if sweep.grid else "random"
    for variant, overrides in _variants(sweep).items():
        base = [*sweep.common, *overrides]
        load(base, f"variants.{variant}")
        for name, value in first.items():
            load([*base, f"{name}={value_text(value)}"], f"{kind}.{name} (variant {variant})")


def sweep_from_yaml(text: str, source: str = "sweep") -> Sweep:
    """A Sweep from YAML text; errors name `source` and the field (the same schema check
    as scenario files, then the sweep's own rules)."""
    try:
        sweep = typed_from_yaml(text, Sweep, source)
    except ScenarioError as error:
        raise SweepError(str(error)) from None
    try:
        _check_meaning(sweep)
    except SweepError as error:
        raise SweepError(f"{source}: {error}") from None
    return sweep


def load_sweep(path: str | Path, check: bool = True) -> Sweep:
    """The sweep file at `path`; a relative scenario path is taken from the file's folder.

    With `check`, also loads the scenario with each variant and swept field once
    (check_scenarios), so a wrong field path is reported before anything runs.
    """
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"sweep file {str(path)!r} does not exist")
    sweep = sweep_from_yaml(path.read_text(), source=str(path))
    beside = path.parent / sweep.scenario
    if Path(sweep.scenario).suffix and not Path(sweep.scenario).is_absolute() and beside.is_file():
        sweep.scenario = str(beside.resolve())
    if check:
        try:
            check_scenarios(sweep)
        except SweepError as error:
            raise SweepError(f"{path}: {error}") from None
    return sweep


# ---------------------------------------------------------------------------------------
# Runs


def value_text(value: float) -> str:
    """A swept number as override text: integral values as integers (so int fields such
    as start.elbow_sign accept them), others with every digit (repr)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def swept_fields(sweep: Sweep) -> list[str]:
    return list(sweep.grid or sweep.random)


def _variants(sweep: Sweep) -> dict[str, list[str]]:
    return dict(sweep.variants) or {"default": []}


def points(sweep: Sweep) -> list[dict[str, float]]:
    """The grid's combinations (last field fastest), or the random sample from `seed`."""
    if sweep.grid:
        names = list(sweep.grid)
        return [
            dict(zip(names, values, strict=True))
            for values in itertools.product(*sweep.grid.values())
        ]
    rng = np.random.default_rng(sweep.seed)
    unit = rng.random((sweep.samples, len(sweep.random)))
    out = []
    for row in unit:
        point = {}
        for u, (name, (low, high)) in zip(row, sweep.random.items(), strict=True):
            if name in sweep.log_scale:
                point[name] = math.exp(math.log(low) + u * (math.log(high) - math.log(low)))
            else:
                point[name] = low + u * (high - low)
        out.append(point)
    return out


def run_id(scenario: str, variant: str, overrides: list[str]) -> str:
    """Stable across processes and sessions: a hash of what defines the run."""
    key = json.dumps([scenario, variant, list(overrides)], separators=(",", ":"))
    return hashlib.sha256(key.encode()).hexdigest()[:12]


def plan_runs(sweep: Sweep) -> list[Run]:
    """Every run, point by point, each point for every variant in turn."""
    runs = []
    for point in points(sweep):
        texts = tuple((name, value_text(v)) for name, v in point.items())
        for variant, overrides in _variants(sweep).items():
            full = [*sweep.common, *overrides, *(f"{name}={text}" for name, text in texts)]
            runs.append(Run(run_id(sweep.scenario, variant, full), variant, texts, tuple(full)))
    return runs


def _no_metrics() -> dict:
    return {name: None for name in METRICS}


def run_one(scenario: str, overrides: list[str]) -> dict:
    """One run in a worker: plain strings in, plain numbers out; never raises.

    Returns {"status": one of STATUSES, "message": str, **METRICS}. A run that diverges
    or loses the wall keeps the metrics of its logs; one that fails (any exception: an
    invalid value, an error while building or simulating) has none.
    """
    from diagrams.build import simulate
    from diagrams.metrics import compute_metrics

    start = time.perf_counter()
    row = {"status": "ok", "message": "", **_no_metrics()}
    try:
        result = simulate(load_scenario(scenario, overrides))
        row["wall_time"] = result.wall_time
        if result.diverged is not None:
            row.update(status="diverged", message=str(result.diverged))
        if result.logs["t"].size:
            metrics = compute_metrics(result.logs, diverged=result.diverged is not None)
            force, error = metrics["normal_force"], metrics["tangential_position_error"]
            row.update(
                status=metrics["status"],
                **{key: metrics[key] for key in METRICS[:5]},
                force_rms_error=metrics["normal_force_error"]["rms"],
                force_min=force["min"],
                force_max=force["max"],
                tangential_rms_error=error["rms"],
                tangential_min=error["min"],
                tangential_max=error["max"],
            )
            if metrics["status"] == "never_touched":
                row["message"] = "never touched the wall"
            elif metrics["status"] == "lost_contact":
                row["message"] = (
                    f"{metrics['lift_offs_after_bouncing']} lift-offs after the bouncing, "
                    f"{metrics['time_off_wall']:.3f} s off the wall"
                    if metrics["bouncing_end_time"] is not None
                    else "the first-contact bouncing never ends"
                )
            elif metrics["status"] == "ok" and force["min"] is None:
                row["message"] = "no samples after the first-contact bouncing"
    except Exception as error:  # a sweep records every failure and goes on
        row = {"status": "failed", "message": _one_line(error), **_no_metrics()}
    row["run_time"] = time.perf_counter() - start
    return row


def _one_line(error: BaseException) -> str:
    text = f"{type(error).__name__}: {error}"
    return " ".join(text.split())


# ---------------------------------------------------------------------------------------
# The results table


def columns(sweep: Sweep) -> list[str]:
    return ["run_id", "variant", *swept_fields(sweep), "status", "message", *METRICS, "overrides"]


def _cell(value) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)  # every digit: the table round-trips the floats exactly
    return str(value)


def read_results(path: Path) -> tuple[list[str] | None, list[dict[str, str]], bool]:
    """(header, complete rows, whether some lines were dropped) of a results table.

    A row cut short by an interruption (the last line without its newline, a wrong
    number of cells, an unknown status, unreadable overrides) is dropped.
    """
    path = Path(path)
    if not path.is_file():
        return None, [], False
    with open(path, newline="") as f:
        text = f.read()
    if not text:
        return None, [], False
    lines = list(csv.reader(io.StringIO(text)))
    header, body = lines[0], lines[1:]
    dropped = not text.endswith("\n")
    if dropped and body:
        body = body[:-1]
    rows = []
    for cells in body:
        row = dict(zip(header, cells, strict=False))
        try:
            complete = (
                len(cells) == len(header)
                and row["run_id"]
                and row["status"] in STATUSES
                and isinstance(json.loads(row["overrides"]), list)
            )
        except (KeyError, ValueError):
            complete = False
        if complete:
            rows.append(row)
        else:
            dropped = True
    return header, rows, dropped


def _write_table(path: Path, header: list[str], rows: list[dict]) -> None:
    from diagrams.outputs import atomic_write

    def write(tmp: Path):
        with open(tmp, "w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=header)
            writer.writeheader()
            writer.writerows(rows)

    atomic_write(path, write)


class _ResultsWriter:
    """Appends one row at a time to results.csv, each on disk before the call returns."""

    def __init__(self, path: Path, header: list[str]):
        new = not path.is_file() or path.stat().st_size == 0
        self._file = open(path, "a", newline="")  # noqa: SIM115 (closed in close())
        self._writer = csv.writer(self._file)
        self._header = header
        if new:
            self._append(header)

    def _append(self, cells: list[str]) -> None:
        self._writer.writerow(cells)
        self._file.flush()
        os.fsync(self._file.fileno())

    def write(self, run: Run, row: dict) -> None:
        values = {
            "run_id": run.run_id,
            "variant": run.variant,
            **dict(run.point),
            **row,
            "overrides": json.dumps(list(run.overrides)),
        }
        self._append([_cell(values.get(name)) for name in self._header])

    def close(self) -> None:
        self._file.close()


# ---------------------------------------------------------------------------------------
# Progress


def _duration_text(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    seconds = int(round(seconds))
    if seconds >= 3600:
        return f"{seconds // 3600}h{seconds % 3600 // 60:02d}m"
    if seconds >= 60:
        return f"{seconds // 60}m{seconds % 60:02d}s"
    return f"{seconds}s"


class Progress:
    """done/total, failures, runs per minute and time left on one line of `stream`,
    redrawn in place on a terminal; elsewhere a line at every 5 % and at the end."""

    WIDTH = 24  # characters of bar

    def __init__(self, total: int, stream=None, enabled: bool = True):
        self.total, self.done, self.not_ok = total, 0, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled and total > 0
        self.tty = self.enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start = time.perf_counter()
        self._printed_step = -1
        if self.enabled:
            self._draw()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        rate = 60.0 * self.done / elapsed if self.done and elapsed > 0 else float("nan")
        left = (self.total - self.done) * 60.0 / rate if self.done else float("nan")
        filled = int(self.WIDTH * self.done / self.total) if self.total else self.WIDTH
        bar = "#" * filled + "." * (self.WIDTH - filled)
        rate_text = f"{rate:.1f}" if math.isfinite(rate) else "?"
        return (
            f"[{bar}] {self.done}/{self.total} runs, {self.not_ok} not ok, "
            f"{rate_text} runs/min, {_duration_text(elapsed)} elapsed, "
            f"ETA {_duration_text(left)}"
        )

    def _draw(self) -> None:
        if self.tty:
            self.stream.write("\r" + self.line() + "\x1b[K")
            self.stream.flush()
            return
        step = 20 * self.done // self.total
        if step != self._printed_step:
            self._printed_step = step
            print(self.line(), file=self.stream, flush=True)

    def update(self, status: str) -> None:
        self.done += 1
        self.not_ok += status != "ok"
        if self.enabled:
            self._draw()

    def close(self) -> None:
        if self.tty:
            self.stream.write("\n")
            self.stream.flush()


# ---------------------------------------------------------------------------------------
# Executing runs: local processes, or Dask


def _checked_row(row) -> dict:
    """A worker's row as the table takes it; anything else becomes a failed row."""
    if not isinstance(row, dict) or row.get("status") not in STATUSES:
        return {
            "status": "failed",
            "message": f"the worker returned {_one_line_text(repr(row))[:200]}, not a row",
            **_no_metrics(),
        }
    return {**_no_metrics(), **row, "message": _one_line_text(row.get("message"))}


def _one_line_text(text) -> str:
    return " ".join(str(text or "").split())


def _died_row(error: BaseException) -> dict:
    return {
        "status": "failed",
        "message": f"worker process died during this run ({_one_line(error)})",
        **_no_metrics(),
    }


def _raised_row(error: BaseException) -> dict:
    return {"status": "failed", "message": _one_line(error), **_no_metrics()}


def _run_local(runs: list[Run], scenario: str, worker, workers: int, record) -> None:
    """Runs on `workers` processes, at most one in flight per process.

    When a process dies, the runs in flight are suspects: a lone suspect is the one that
    killed it and is recorded as failed; several are rerun one at a time in a fresh
    pool, so that only the run that kills its process again is recorded as failed.
    """
    queue = deque(runs)
    while queue:
        suspects = _run_pool(queue, scenario, worker, workers, record)
        if len(suspects) == 1:
            record(suspects[0][0], _died_row(suspects[0][1]))
            continue
        for run, _ in suspects:
            with ProcessPoolExecutor(max_workers=1) as alone:
                try:
                    row = alone.submit(worker, scenario, list(run.overrides)).result()
                except BrokenProcessPool as error:
                    row = _died_row(error)
                except Exception as error:
                    row = _raised_row(error)
            record(run, row)


def _run_pool(queue: deque, scenario: str, worker, workers: int, record) -> list:
    """Takes runs from `queue` until it is empty or a process dies; returns the runs in
    flight when one died, with the error (empty if none did)."""
    pool = ProcessPoolExecutor(max_workers=workers)
    in_flight = {}
    try:
        while queue or in_flight:
            broken = False
            while queue and len(in_flight) < workers and not broken:
                run = queue.popleft()
                try:
                    in_flight[pool.submit(worker, scenario, list(run.overrides))] = run
                except BrokenProcessPool:  # it broke since the last run came back
                    queue.appendleft(run)
                    broken = True
            suspects = []
            if not broken:
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for future in done:
                    _sort_out(future, in_flight.pop(future), suspects, record)
                broken = bool(suspects)
            if broken:
                for future, run in in_flight.items():  # a broken pool ends every future
                    _sort_out(future, run, suspects, record)
                return suspects
        return []
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _sort_out(future, run: Run, suspects: list, record) -> None:
    """Records a finished future's row, or adds its run to `suspects` if its process died."""
    error = future.exception()
    if isinstance(error, BrokenProcessPool):
        suspects.append((run, error))
    else:
        record(run, future.result() if error is None else _raised_row(error))


def _dask_client(scheduler: str, stack: contextlib.ExitStack):
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SweepError(
            "a Dask scheduler was asked for but Dask is not installed; "
            "install with pip install -e '.[dask]'"
        ) from None
    if scheduler.startswith("local:"):
        try:
            n = int(scheduler.removeprefix("local:"))
        except ValueError:
            n = 0
        if n < 1:
            raise SweepError(f"scheduler {scheduler!r}: expected local:N with N >= 1")
        import logging

        cluster = stack.enter_context(
            LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
        )
        return stack.enter_context(Client(cluster))
    try:
        return stack.enter_context(Client(scheduler))
    except OSError as error:
        raise SweepError(f"scheduler {scheduler!r}: cannot connect ({error})") from None


def _run_dask(runs: list[Run], scenario: str, worker, scheduler: str, record) -> str:
    """Runs as Dask tasks on `scheduler` ("local:N" starts a local cluster of N
    single-threaded worker processes). Dask retries a task whose worker died (up to
    its `distributed.scheduler.allowed-failures`), then reports it; that is a failed
    row. Returns a description of the workers."""
    from dask.distributed import as_completed

    with contextlib.ExitStack() as stack:
        client = _dask_client(scheduler, stack)
        threads = sum(client.nthreads().values())
        futures = {
            client.submit(worker, scenario, list(run.overrides), pure=False): run for run in runs
        }
        try:
            for future in as_completed(futures):
                run = futures.pop(future)
                try:
                    row = future.result()
                except Exception as error:
                    row = _raised_row(error)
                record(run, row)
                future.release()
        finally:
            client.cancel(list(futures))
        return f"Dask at {client.scheduler.address} ({threads} worker threads)"


# ---------------------------------------------------------------------------------------
# The sweep


@dataclass
class SweepSummary:
    total: int  # runs in the sweep
    skipped: int  # already in results.csv
    executed: int  # run by this call
    counts: dict[str, int]  # status → rows of this sweep in results.csv
    executed_counts: dict[str, int]  # status → runs executed by this call
    elapsed: float  # s, this call's runs (0 when there were none)
    workers: str  # where they ran
    out_dir: Path

    @property
    def runs_per_minute(self) -> float | None:
        return 60.0 * self.executed / self.elapsed if self.executed and self.elapsed else None

    def text(self) -> str:
        table = ", ".join(f"{self.counts[s]} {s}" for s in STATUSES)
        ran = ", ".join(f"{self.executed_counts[s]} {s}" for s in STATUSES)
        lines = [f"sweep: {self.total} run{'s' if self.total != 1 else ''} in the table ({table})"]
        if self.executed:
            lines.append(
                f"  this call: {self.executed} run{'s' if self.executed != 1 else ''} ({ran}) "
                f"in {_duration_text(self.elapsed)} on {self.workers}: "
                f"{self.runs_per_minute:.1f} runs/min"
            )
        if self.skipped:
            lines.append(f"  {self.skipped} already in {RESULTS}, not rerun")
        lines.append(f"  wrote {self.out_dir}/{RESULTS}, {FIGURE}, {BASE_SCENARIO}")
        return "\n".join(lines)


def _check_base_scenario(sweep: Sweep, out: Path, has_rows: bool) -> None:
    """Keeps OUT/scenario.yaml, the scenario with every field before the runs'
    overrides; refuses to add rows to a table made with a different one.

    Run ids hash the scenario's name and the overrides, not what the name stands for:
    after thesis_ch4.yaml (or a default in the code) changes, the old rows would pass for
    done. This catches every change visible in the scenario's fields (not a change in
    the systems' code).
    """
    import difflib

    from diagrams.outputs import atomic_write_text, provenance

    try:
        base = scenario_to_yaml(load_scenario(sweep.scenario))
    except ScenarioError as error:
        raise SweepError(f"scenario: {error}") from None
    recorded = out / BASE_SCENARIO
    if has_rows and recorded.is_file() and recorded.read_text() != base:
        changed = [
            line.strip()
            for line in difflib.unified_diff(
                recorded.read_text().splitlines(), base.splitlines(), lineterm="", n=0
            )
            if line[:1] in "+-" and not line.startswith(("+++", "---"))
        ]
        raise SweepError(
            f"{out / RESULTS} was made with a different {sweep.scenario} "
            f"({'; '.join(changed[:6])}); use another output folder, or remove the "
            "folder to rerun everything"
        )
    atomic_write_text(recorded, base)
    # The versions that made the rows, so the table can be regenerated from its folder.
    atomic_write_text(out / "provenance.json", json.dumps(provenance(), indent=2) + "\n")


def pending_runs(runs: list[Run], rows: list[dict]) -> list[Run]:
    """The runs without a row in `rows`."""
    done = {r["run_id"] for r in rows}
    return [run for run in runs if run.run_id not in done]


def run_sweep(
    sweep: Sweep,
    out_dir: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
    worker=run_one,
    progress: bool = True,
    plot: bool = True,
) -> SweepSummary:
    """Runs what OUT/results.csv lacks of `sweep`, appending each row as it finishes,
    then draws OUT/sweep.png from the table.

    workers: local worker processes (ignored with `scheduler`). scheduler: a Dask
    scheduler address, or "local:N" for a local Dask cluster of N processes.
    retry_failed: rerun the runs whose row says failed (their rows are replaced).
    worker: the function each run calls, worker(scenario, overrides) -> row dict; it
    must be importable by the workers (a module-level function). Default run_one.
    On Dask, a scenario given as a file must be readable at the same path on the
    workers (a packaged scenario name always is), and the workers need this package.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / RESULTS
    header = columns(sweep)
    existing_header, rows, dropped = read_results(path)
    if existing_header is not None and existing_header != header:
        raise SweepError(
            f"{path}: its columns ({', '.join(existing_header)}) are not this sweep's "
            f"({', '.join(header)}); use another output folder or move the file"
        )
    if retry_failed and any(r["status"] == "failed" for r in rows):
        rows, dropped = [r for r in rows if r["status"] != "failed"], True
    _check_base_scenario(sweep, out, has_rows=bool(rows))
    if dropped:
        _write_table(path, header, rows)
    runs = plan_runs(sweep)
    todo = pending_runs(runs, rows)
    executed = dict.fromkeys(STATUSES, 0)
    bar = Progress(len(todo), enabled=progress)
    writer = _ResultsWriter(path, header)

    def record(run: Run, row) -> None:
        row = _checked_row(row)
        writer.write(run, row)
        executed[row["status"]] += 1
        bar.update(row["status"])

    where = f"{workers} local process{'es' if workers != 1 else ''}"
    start = time.perf_counter()
    try:
        if todo and scheduler:
            where = _run_dask(todo, sweep.scenario, worker, scheduler, record)
        elif todo:
            _run_local(todo, sweep.scenario, worker, workers, record)
    finally:
        elapsed = time.perf_counter() - start if todo else 0.0
        writer.close()
        bar.close()
    ids = {run.run_id for run in runs}
    _, rows, _ = read_results(path)
    mine = [r for r in rows if r["run_id"] in ids]
    if plot:
        write_plot(mine, sweep, out / FIGURE)
    return SweepSummary(
        total=len(runs),
        skipped=len(runs) - len(todo),
        executed=len(todo),
        counts={s: sum(r["status"] == s for r in mine) for s in STATUSES},
        executed_counts=executed,
        elapsed=elapsed,
        workers=where,
        out_dir=out,
    )


# ---------------------------------------------------------------------------------------
# The figure


def _label(name: str) -> str:
    text, unit = FIELD_LABELS.get(name) or METRIC_LABELS.get(name) or (name, None)
    if name in FIELD_LABELS:
        text = f"{text} ({name})"
    return f"{text} [{unit}]" if unit else text


def _value_label(name: str, value: str) -> str:
    unit = FIELD_LABELS.get(name, (None, None))[1]
    return f"{name} = {value}" + (f" {unit}" if unit else "")


def _number(text: str) -> float:
    return float(text) if text not in ("", None) else math.nan


def plot_figure(rows: list[dict], sweep: Sweep):
    """`plot.y` against `plot.x` from results rows: one line per variant, one panel per
    combination of the other swept fields that take more than one value (a random
    sweep: one scatter panel). Runs not "ok" break the line and are marked × at the
    panel's foot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.transforms import blended_transform_factory

    fields = swept_fields(sweep)
    x_name, y_name = sweep.plot.x or fields[0], sweep.plot.y
    variants = list(_variants(sweep))
    others = [f for f in fields if f != x_name and len({r[f] for r in rows}) > 1]
    if sweep.random:
        others = []
    groups = sorted(
        {tuple(r[f] for f in others) for r in rows}, key=lambda g: [float(v) for v in g]
    )
    groups = groups or [()]
    ncols = min(len(groups), 3)
    nrows = math.ceil(len(groups) / ncols)
    width = max(4.2 * ncols + 0.6, 6.4)  # in
    figure = Figure(figsize=(width, 3.6 * nrows + 0.8), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    colors = {v: f"C{i}" for i, v in enumerate(variants)}
    for ax, group in zip(axes.flat, groups, strict=False):
        in_group = [r for r in rows if tuple(r[f] for f in others) == group]
        foot = blended_transform_factory(ax.transData, ax.transAxes)
        for variant in variants:
            mine = sorted(
                (r for r in in_group if r["variant"] == variant), key=lambda r: float(r[x_name])
            )
            x = np.array([float(r[x_name]) for r in mine])
            y = np.array([_number(r[y_name]) if r["status"] == "ok" else math.nan for r in mine])
            style = {"linestyle": "none"} if sweep.random else {"linestyle": "-"}
            ax.plot(x, y, marker="o", markersize=4, color=colors[variant], label=variant, **style)
            bad = [float(r[x_name]) for r in mine if r["status"] != "ok"]
            if bad:
                ax.plot(
                    bad,
                    [0.03] * len(bad),
                    "x",
                    color=colors[variant],
                    transform=foot,
                    markersize=8,
                    label=f"{variant}: not ok (see status)",
                )
        if others:
            ax.set_title(
                ", ".join(_value_label(f, v) for f, v in zip(others, group, strict=True)),
                fontsize=9,
            )
        ax.grid(True, alpha=0.3)
        if sweep.plot.log_x or x_name in sweep.log_scale:
            ax.set_xscale("log")
        if sweep.plot.log_y:
            ax.set_yscale("log")
    for ax in axes.flat[len(groups) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(_label(x_name))
    for ax in axes[:, 0]:
        ax.set_ylabel(_label(y_name))
    axes.flat[0].legend(fontsize=8)
    n_bad = sum(r["status"] != "ok" for r in rows)
    title = (
        f"{_label(y_name).split(' [')[0]} vs {x_name}: {Path(sweep.scenario).stem}, "
        f"{len(rows)} runs" + (f", {n_bad} not ok (×)" if n_bad else "")
    )
    fixed = [f for f in fields if f != x_name and f not in others and not sweep.random]
    if fixed:
        title += "; " + ", ".join(_value_label(f, rows[0][f]) for f in fixed)
    figure.suptitle(textwrap.fill(title, width=int(11 * width)), fontsize=10)
    figure.tight_layout()
    return figure


def write_plot(rows: list[dict], sweep: Sweep, path: Path) -> Path | None:
    """sweep.png from the rows (None when there are none)."""
    from diagrams.outputs import atomic_write

    if not rows:
        return None
    figure = plot_figure(rows, sweep)
    return atomic_write(path, lambda tmp: figure.savefig(tmp, format="png"))


# ---------------------------------------------------------------------------------------
# Command line (diagrams/cli.py: `contour sweep`)


def main(
    sweep_file: str,
    out_dir: str | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
) -> int:
    """`contour sweep FILE`: writes OUT/results.csv, sweep.png and sweep.yaml (the file's
    copy); prints the summary. Exit 0 when every run has a row, whatever its status."""
    from diagrams.outputs import atomic_write_text

    if workers < 1:
        raise SweepError(f"--workers: expected at least 1, got {workers}")
    sweep = load_sweep(sweep_file)
    out = Path(out_dir or Path("out") / Path(sweep_file).stem)
    atomic_write_text(out / SWEEP_COPY, Path(sweep_file).read_text())
    try:
        summary = run_sweep(
            sweep, out, workers=workers, scheduler=scheduler, retry_failed=retry_failed
        )
    except KeyboardInterrupt:
        _, rows, _ = read_results(out / RESULTS)
        print(
            f"\ninterrupted: {len(rows)} rows are in {out / RESULTS}; "
            "the same command runs the rest",
            file=sys.stderr,
        )
        return 130
    print(summary.text())
    return 0
