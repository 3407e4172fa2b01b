"""One runner for every many-run study: sweep, ablation, calibration, derivative study,
claim robustness (and `simulate_scenarios` for a handful of runs whose logs are wanted).

A study is a list of `Job`s: the columns that name it in the table (`labels`) and the
scenarios it runs (`specs`: scenario name or file, override strings). The parent loads
each job's scenarios (a bad override fails that job only, with its one-line message)
and sends the loaded `Scenario`s, structured, to a worker function that returns one
flat row: `status` (diagrams.metrics.STATUSES, or failed), `message`, and named numbers
with their units in the names (diagrams.metrics.ROW for a simulation).

`run_jobs` appends each row to OUT/results.csv as it finishes, flushed before the next,
so an interrupted study loses nothing and a rerun runs only what the table lacks (a
job's `key` is a hash of its labels and specs; OUT/scenarios/ keeps each base scenario
with every field, and a rerun after one changed is refused). Runs go to local worker
processes, at most one in flight per process; a process that dies fails only its job;
or to Dask distributed (`scheduler="tcp://HOST:PORT"` or `"local:N"`, the `dask` extra).
A progress bar with the time left goes to stderr.

Stopping: SIGINT (Ctrl-C) or SIGTERM stop a study within a second or so: the worker
processes are killed, not waited for (their runs are lost, the finished rows are kept),
and the caller sees a KeptInterrupt (a KeyboardInterrupt) whose message, one line, says
how many rows the table holds: the CLI prints it alone and exits 130. The workers
ignore SIGINT (a terminal's Ctrl-C is the parent's to handle) and, on Linux, are killed
by the kernel when the parent dies, even by SIGKILL.
One study at a time writes a folder: OUT/.results.lock, held for the whole run_jobs.
"""

import contextlib
import copyreg
import ctypes
import difflib
import hashlib
import json
import os
import signal
import socket
import struct
import sys
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlsplit

from contour_tracking.diagrams import plugins
from contour_tracking.diagrams.metrics import (
    ROW,
    STABILITY_ROW,
    WALL_TIME,
    compute_metrics,
    metrics_row,
    stability,
)
from contour_tracking.diagrams.outputs import (
    KeptInterrupt,
    KeptSoFar,
    atomic_write_text,
    provenance,
)
from contour_tracking.diagrams.scenario import (
    ScenarioError,
    load_scenario,
    scenario_from_yaml,
    scenario_to_yaml,
)
from contour_tracking.diagrams.studies.progress import Progress, duration_text
from contour_tracking.diagrams.studies.results_table import (
    RESULTS,
    RUN_TIME,
    STATUSES,
    ResultsWriter,
    RunnerError,
    decoded,
    header,
    one_line,
    read_results,
    text_cell,
    write_table,
)
from contour_tracking.diagrams.typed_yaml import read_text

SCENARIOS = "scenarios"  # OUT/scenarios/<stem>.yaml: each base scenario, every field
PROVENANCE = "provenance.json"  # OUT/provenance.json: the versions that made the rows
LOCK = ".results.lock"  # OUT/.results.lock: flock'ed by the study writing OUT, its pid inside
# What every study writes in OUT (a pattern → what it is): no name from a study's file
# may be one of them (outputs.plain_name's `taken`).
STUDY_FILES = {
    RESULTS: "its results table",
    SCENARIOS: "each base scenario with every field",
    PROVENANCE: "the versions that made the rows",
}
DASK_CONNECT_TIMEOUT = 10.0  # s for a Dask scheduler to answer before the study gives up
DASK_SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
PR_SET_PDEATHSIG = 1  # linux/prctl.h
_LOCKS: set[int] = set()  # descriptors of the OUT/.results.lock this process holds
SIMULATION_ROW = (*(c.name for c in ROW), WALL_TIME)  # what simulation_row returns


def _simulator_config(fields: dict):
    from pydrake.systems.analysis import SimulatorConfig

    return SimulatorConfig(**fields)


def _reduce_simulator_config(config):
    return _simulator_config, ({f.name: getattr(config, f.name) for f in config.__fields__},)


def _send_scenarios_whole() -> None:
    """A Scenario crosses to the workers as it is, but for its Drake SimulatorConfig,
    which does not pickle: it goes as its fields."""
    from pydrake.systems.analysis import SimulatorConfig

    copyreg.pickle(SimulatorConfig, _reduce_simulator_config)


_send_scenarios_whole()


@dataclass(frozen=True)
class Job:
    key: str  # stable across processes and sessions: what a rerun recognises
    labels: tuple[tuple[str, str], ...]  # (column, text): what names the job in the table
    specs: tuple[tuple[str, tuple[str, ...]], ...]  # (scenario, overrides) per scenario
    args: tuple = ()  # plain values passed to the worker after the scenarios


def job(labels: dict, *specs: tuple[str, list[str]], args: tuple = ()) -> Job:
    """A Job whose key hashes its labels and specs."""
    labels = tuple((str(k), str(v)) for k, v in labels.items())
    specs = tuple((str(name), tuple(overrides)) for name, overrides in specs)
    text = json.dumps([labels, specs], separators=(",", ":"))
    return Job(hashlib.sha256(text.encode()).hexdigest()[:12], labels, specs, args)


# ---------------------------------------------------------------------------------------
# Rows


def failed_row(error: BaseException | str) -> dict:
    text = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
    return {"status": "failed", "message": one_line(text)}


def status_message(metrics: dict) -> str:
    """Why a run is not `ok` or has no statistics, in a few words ("" when it is `ok`
    and has them): the lift-offs of a run that lost contact after its bouncing, else
    compute_metrics' statistics_note."""
    if metrics["status"] == "lost_contact" and metrics["bouncing_end_time"] is not None:
        return (
            f"{metrics['lift_offs_after_bouncing']} lift-offs after the bouncing, "
            f"{metrics['time_off_wall']:.3f} s off the wall"
        )
    return metrics["statistics_note"] or ""


def result_row(result, metrics: dict | None = None) -> dict:
    """A SimulationResult as SIMULATION_ROW, with its status's message."""
    diverged = result.diverged is not None
    if metrics is None:
        metrics = compute_metrics(
            result.logs, diverged=diverged, torque_limits=result.torque_limits
        )
    return {
        **metrics_row(metrics),
        "message": str(result.diverged) if diverged else status_message(metrics),
        WALL_TIME: result.wall_time,
    }


def simulation_row(scenario) -> dict:
    """The default worker: simulate one scenario, return its row (no logs)."""
    from contour_tracking.diagrams.build import simulate

    return result_row(simulate(scenario))


def _call(worker, scenarios: tuple, args: tuple) -> dict:
    """What runs in the worker process: never raises, always says how long it took."""
    start = time.perf_counter()
    try:
        row = worker(*scenarios, *args)
    except Exception as error:  # a study records every failure and goes on
        row = failed_row(error)
    if not isinstance(row, dict) or row.get("status") not in STATUSES:
        row = failed_row(f"the worker returned {one_line(repr(row))[:200]}, not a row")
    return {**row, RUN_TIME: time.perf_counter() - start}


def _load(job: Job):
    """The job's scenarios, loaded; a failed row when one does not load."""
    try:
        return _load_or_raise(job)
    except ScenarioError as error:
        return failed_row(error)


# ---------------------------------------------------------------------------------------
# Signals: SIGTERM as Ctrl-C in the parent; workers that ignore Ctrl-C and die with it.


def _raise_interrupt(signum, frame):
    raise KeyboardInterrupt  # SIGTERM is treated as Ctrl-C


def install_signal_handlers() -> None:
    """SIGTERM raises KeyboardInterrupt in the main thread, as Ctrl-C (SIGINT) does; a
    signal already ignored (SIG_IGN, e.g. under nohup) stays ignored. For a program's
    main (diagrams.entry does the same for the `contour` script)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.SIG_DFL:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        signal.signal(signal.SIGTERM, _raise_interrupt)


@contextlib.contextmanager
def _signals_as_interrupts():
    """install_signal_handlers while a study runs (the handlers before it after)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    install_signal_handlers()
    try:
        yield
    finally:
        for number, handler in before.items():
            if handler is not None:  # None: set from outside Python; leave it
                signal.signal(number, handler)


@contextlib.contextmanager
def _signals_held():
    """SIGINT and SIGTERM ignored while a study that is stopping cleans up (a second
    Ctrl-C would cut the cleaning short, not make the stop any quicker)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    before = {s: signal.signal(s, signal.SIG_IGN) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for number, handler in before.items():
            if handler is not None:
                signal.signal(number, handler)


def _worker_started(parent: int) -> None:
    """Each local worker process's first act: SIGINT ignored (a terminal sends Ctrl-C to
    the whole process group; the parent decides), SIGTERM back to its default (the
    parent's handler is inherited by fork), the parent's table lock not held (a fork
    inherits its descriptor), and on Linux death with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    for fd in _LOCKS:
        with contextlib.suppress(OSError):
            os.close(fd)
    _LOCKS.clear()
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL))
    if os.getppid() != parent:  # the parent died before the line above took effect
        os._exit(1)


def _kill(pool: ProcessPoolExecutor) -> None:
    """Ends the pool now: pending jobs cancelled, its processes killed mid-run."""
    processes = list((getattr(pool, "_processes", None) or {}).values())  # before shutdown
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        with contextlib.suppress(Exception):
            process.kill()
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(timeout=1.0)


@contextlib.contextmanager
def _processes(workers: int):
    """A ProcessPoolExecutor of `workers` processes (see _worker_started), shut down
    after its jobs; on an interruption (or any error) killed instead, at once."""
    pool = ProcessPoolExecutor(
        max_workers=workers, initializer=_worker_started, initargs=(os.getpid(),)
    )
    try:
        yield pool
        pool.shutdown(wait=True, cancel_futures=True)
    except BaseException:
        with _signals_held():
            _kill(pool)
        raise


# ---------------------------------------------------------------------------------------
# Executing jobs: local processes, or Dask. `task(job)` is (function, *arguments) to
# submit, or a row when the job failed before it could be sent; `record(job, value)`
# takes what came back (a row dict, or whatever the function returns).


def _died_row(error: BaseException) -> dict:
    return failed_row(f"worker process died during this run ({type(error).__name__}: {error})")


def _run_local(jobs: list[Job], task, workers: int, record) -> None:
    """Jobs on `workers` processes, at most one in flight per process.

    When a process dies, the jobs in flight are suspects: a lone suspect is the one that
    killed it and is recorded as failed; several are rerun one at a time in a fresh
    pool, so that only the job that kills its process again is recorded as failed.
    """
    queue = deque(jobs)
    while queue:
        suspects = _run_pool(queue, task, workers, record)
        if len(suspects) == 1:
            record(suspects[0][0], _died_row(suspects[0][1]))
            continue
        for job, _ in suspects:
            with _processes(1) as alone:
                try:
                    value = alone.submit(*task(job)).result()
                except BrokenProcessPool as error:
                    value = _died_row(error)
                except Exception as error:
                    value = failed_row(error)
            record(job, value)


def _run_pool(queue: deque, task, workers: int, record) -> list:
    """Takes jobs from `queue` until it is empty or a process dies; returns the jobs in
    flight when one died, with the error (empty if none did)."""
    in_flight = {}
    with _processes(workers) as pool:
        while queue or in_flight:
            broken = False
            while queue and len(in_flight) < workers and not broken:
                job = queue.popleft()
                submission = task(job)
                if isinstance(submission, dict):  # it failed before it could be sent
                    record(job, submission)
                    continue
                try:
                    in_flight[pool.submit(*submission)] = job
                except BrokenProcessPool:  # it broke since the last job came back
                    queue.appendleft(job)
                    broken = True
            suspects = []
            if not broken and in_flight:
                done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
                for future in done:
                    _sort_out(future, in_flight.pop(future), suspects, record)
                broken = bool(suspects)
            if broken:
                for future, job in in_flight.items():  # a broken pool ends every future
                    _sort_out(future, job, suspects, record)
                return suspects
        return []


def _sort_out(future, job: Job, suspects: list, record) -> None:
    """Records a finished future's value, or adds its job to `suspects` if its process died."""
    error = future.exception()
    if isinstance(error, BrokenProcessPool):
        suspects.append((job, error))
    else:
        record(job, future.result() if error is None else failed_row(error))


MAX_RUNS = 100_000  # a study's runs: a day and more on 2 workers at ~150 runs/min


def check_run_count(runs: int, source: str, counted: str) -> None:
    """RunnerError when a study counts more than MAX_RUNS runs, before any is listed:
    `source: N runs (counted); a study holds at most MAX_RUNS`."""
    if runs > MAX_RUNS:
        raise RunnerError(f"{source}: {runs} runs ({counted}); a study holds at most {MAX_RUNS}")


def check_count(option: str, value: int) -> None:
    """RunnerError unless `value`, a count given as `option` (--workers, --dask-local,
    --budget), is at least 1: one line as the scenario's are (`--workers = 0: must be
    >= 1`)."""
    if value < 1:
        raise RunnerError(f"{option} = {value}: must be >= 1")


def check_scheduler(scheduler: str) -> None:
    """RunnerError unless `scheduler` is "local:N" (N >= 1: --dask-local N) or a Dask
    scheduler's address, [tcp://]HOST:PORT (or tls://, ws://, wss://, ucx://), before
    anything runs."""
    if scheduler.startswith("local:"):
        n = scheduler.removeprefix("local:")
        try:
            count = int(n)
        except ValueError:
            raise RunnerError(f"--dask-local = {n!r}: must be a whole number >= 1") from None
        check_count("--dask-local", count)
        return
    url = scheduler if "://" in scheduler else f"tcp://{scheduler}"
    try:
        parts = urlsplit(url)
        port = parts.port
    except ValueError:
        parts, port = None, None
    if (
        parts is None
        or parts.scheme not in DASK_SCHEMES
        or not parts.hostname
        or port is None
        or parts.path not in ("", "/")
        or parts.query
        or parts.fragment
    ):
        raise RunnerError(
            f"--scheduler {scheduler!r}: not a Dask scheduler address; expected "
            f"tcp://HOST:PORT (or {', '.join(f'{s}://' for s in DASK_SCHEMES[1:])}), "
            "e.g. tcp://127.0.0.1:8786"
        )


def _dask_client(scheduler: str, stack: contextlib.ExitStack):
    """(Client, its LocalCluster or None) for `scheduler`, closed with `stack`."""
    check_scheduler(scheduler)
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise RunnerError(
            "a Dask scheduler was asked for but Dask is not installed; "
            "install with pip install -e '.[dask]'"
        ) from None
    if scheduler.startswith("local:"):
        n = int(scheduler.removeprefix("local:"))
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
        return stack.enter_context(Client(cluster)), cluster
    try:
        return stack.enter_context(Client(scheduler, timeout=DASK_CONNECT_TIMEOUT)), None
    except (OSError, TimeoutError) as error:
        raise _no_answer(scheduler, error) from None


def _no_answer(scheduler: str, error) -> RunnerError:
    return RunnerError(
        f"--scheduler {scheduler!r}: no Dask scheduler answered within "
        f"{DASK_CONNECT_TIMEOUT:g} s ({one_line(error) or 'no answer'})"
    )


def probe_scheduler(scheduler: str) -> None:
    """A remote scheduler's handshake read within DASK_CONNECT_TIMEOUT, before the study
    shows its progress: RunnerError, one line, if none answers or what answers is not
    Dask (its first message's claimed size checked before Dask's reader allocates it)."""
    check_scheduler(scheduler)
    if scheduler.startswith("local:"):
        return
    try:
        _first_message_size(scheduler)
        _answers(scheduler)
    except (OSError, TimeoutError) as error:  # refused, or no answer within the timeout
        raise _no_answer(scheduler, error) from None
    except RunnerError:
        raise
    except Exception as error:  # a handshake of garbage that Dask's reader cannot parse
        raise RunnerError(
            f"--scheduler {scheduler!r}: answered, but not as a Dask scheduler "
            f"({type(error).__name__}: {one_line(error)})"
        ) from None


MAX_HANDSHAKE = 1 << 20  # bytes: a Dask handshake is a few hundred


def _first_message_size(scheduler: str) -> None:
    """On tcp://, the size the server's first message claims (a Dask scheduler sends its
    handshake on connecting: an 8-byte length first), read within DASK_CONNECT_TIMEOUT;
    RunnerError when it is no handshake's, before Dask's reader allocates it."""
    if not scheduler.startswith("tcp://") and "://" in scheduler:
        return  # tls, ws, ucx: their own framing
    host, _, port = scheduler.removeprefix("tcp://").rpartition(":")
    deadline = time.monotonic() + DASK_CONNECT_TIMEOUT
    with socket.create_connection((host.strip("[]"), int(port)), DASK_CONNECT_TIMEOUT) as sock:
        prefix = b""
        while len(prefix) < 8:
            sock.settimeout(max(deadline - time.monotonic(), 1e-3))
            chunk = sock.recv(8 - len(prefix))
            if not chunk:
                raise ConnectionResetError("closed the connection before its handshake")
            prefix += chunk
    (size,) = struct.unpack("<Q", prefix)
    if size > MAX_HANDSHAKE:
        raise RunnerError(
            f"--scheduler {scheduler!r}: answered, but not as a Dask scheduler (its first "
            f"message claims {size} bytes; a handshake is under {MAX_HANDSHAKE})"
        )


def _answers(scheduler: str) -> None:
    """Connects to the scheduler and reads its handshake, within DASK_CONNECT_TIMEOUT
    (TimeoutError or OSError if not). Client(timeout=) does not bound the handshake: a
    server that accepts the connection and never answers would hang the study."""
    import asyncio

    from distributed.comm import connect

    async def handshake():
        comm = await connect(scheduler, timeout=DASK_CONNECT_TIMEOUT)
        await comm.close()

    async def bounded():
        await asyncio.wait_for(handshake(), DASK_CONNECT_TIMEOUT)

    asyncio.run(bounded())


def _run_dask(jobs: list[Job], task, scheduler: str, record) -> str:
    """Jobs as Dask tasks on `scheduler` ("local:N" starts a local cluster of N
    single-threaded worker processes). Dask retries a task whose worker died (up to
    its `distributed.scheduler.allowed-failures`), then reports it; that is a failed
    row. Returns a description of the workers."""
    from dask.distributed import as_completed

    with contextlib.ExitStack() as stack:
        client, cluster = _dask_client(scheduler, stack)
        try:
            for path in plugins.file_plugins():  # installed plug-ins are the workers' own
                client.upload_file(str(path))
            threads = sum(client.nthreads().values())
            futures = {}
            for job in jobs:
                submission = task(job)
                if isinstance(submission, dict):
                    record(job, submission)
                else:
                    futures[client.submit(*submission, pure=False)] = job
            try:
                for future in as_completed(futures):
                    job = futures.pop(future)
                    try:
                        value = future.result()
                    except Exception as error:
                        value = failed_row(error)
                    record(job, value)
                    future.release()
            finally:
                client.cancel(list(futures))
        except BaseException:
            if cluster is not None:
                with _signals_held():
                    _stop_local_workers(cluster)
            raise
        return f"Dask at {client.scheduler.address} ({threads} worker threads)"


def _stop_local_workers(cluster) -> None:
    """A local cluster's worker processes ended now, their runs lost (closing the
    cluster would give each busy worker 4 s to finish first)."""
    import asyncio

    async def close():
        nannies = list(cluster.workers.values())
        await asyncio.gather(*(n.close(timeout=0.5) for n in nannies), return_exceptions=True)

    with contextlib.suppress(Exception):
        cluster.sync(close)


def _execute(jobs: list[Job], task, workers: int, scheduler: str | None, record) -> str:
    """Every job, locally or on Dask; returns where they ran."""
    check_count("--workers", workers)
    if scheduler:
        return _run_dask(jobs, task, scheduler, record)
    _run_local(jobs, task, workers, record)
    return f"{workers} local process{'es' if workers != 1 else ''}"


# ---------------------------------------------------------------------------------------
# A study's jobs into its table


@dataclass
class Outcome:
    rows: list[dict]  # one per job, in job order, numbers as numbers
    skipped: int  # already in the table
    executed_counts: dict[str, int]  # status → jobs run by this call
    elapsed: float  # s, this call's jobs (0 when there were none)
    workers: str  # where they ran
    path: Path  # the table
    counts: dict[str, int] = field(init=False)  # status → the study's rows

    def __post_init__(self):
        self.counts = {s: sum(r["status"] == s for r in self.rows) for s in STATUSES}

    @property
    def executed(self) -> int:
        return sum(self.executed_counts.values())

    @property
    def runs_per_minute(self) -> float | None:
        return 60.0 * self.executed / self.elapsed if self.executed and self.elapsed else None

    def text(self) -> str:
        def plural(n):
            return f"{n} run{'s' if n != 1 else ''}"

        table = ", ".join(f"{self.counts[s]} {s}" for s in STATUSES)
        ran = ", ".join(f"{self.executed_counts[s]} {s}" for s in STATUSES)
        lines = [f"{plural(len(self.rows))} in {self.path} ({table})"]
        if self.executed:
            lines.append(
                f"  this call: {plural(self.executed)} ({ran}) in "
                f"{duration_text(self.elapsed)} on {self.workers}: "
                f"{self.runs_per_minute:.1f} runs/min"
            )
        if self.skipped:
            lines.append(f"  {self.skipped} already in {RESULTS}, not rerun")
        return "\n".join(lines)

    def require_no_failures(self) -> None:
        """Raises RunnerError naming the first failed job, for studies that need every row."""
        failed = [r for r in self.rows if r["status"] == "failed"]
        if failed:
            raise RunnerError(
                f"{len(failed)} of {len(self.rows)} runs failed (first: {failed[0]['message']}); "
                f"see {self.path}; rerun with --retry-failed"
            )


def after_the_runs(table: Path, rows: int, outputs, written=()) -> KeptSoFar:
    """What a study writes from its complete table (`outputs`, paths), for the line a
    Ctrl-C or SIGTERM meanwhile prints (outputs.KeptSoFar): the table, all `rows` rows
    of it, and `written` are kept; the same command writes the rest, running nothing."""
    return KeptSoFar(
        outputs,
        written=[f"{table} (all {rows} rows)", *written],
        then="the same command writes the rest from the table, rerunning no run",
    )


def _as_now(recorded: Path) -> str | None:
    """A recorded base scenario as this code's schema writes it: a field added since,
    at its default, is no difference; one that no longer loads is (None)."""
    try:
        return scenario_to_yaml(scenario_from_yaml(read_text(recorded), str(recorded)))
    except ScenarioError:
        return None


def _check_scenarios(jobs: list[Job], out: Path, has_rows: bool) -> None:
    """Keeps OUT/scenarios/<stem>.yaml, each base scenario with every field before the
    jobs' overrides; refuses to add rows to a table made with a different one.

    Job keys hash the scenario's name and the overrides, not what the name stands for:
    after thesis_ch4.yaml (or a default in the code) changes, the old rows would pass for
    done. This catches every change visible in the scenario's fields (not a change in
    the systems' code).
    """
    for name in dict.fromkeys(name for j in jobs for name, _ in j.specs):
        try:
            base = scenario_to_yaml(load_scenario(name))
        except ScenarioError as error:
            raise RunnerError(f"scenario: {error}") from None
        recorded = out / SCENARIOS / f"{Path(name).stem}.yaml"
        if has_rows and recorded.is_file() and _as_now(recorded) != base:
            changed = [
                line.strip()
                for line in difflib.unified_diff(
                    recorded.read_text().splitlines(), base.splitlines(), lineterm="", n=0
                )
                if line[:1] in "+-" and not line.startswith(("+++", "---"))
            ]
            raise RunnerError(
                f"{out / RESULTS} was made with a different {name} "
                f"({'; '.join(changed[:6])}); use another output folder, or remove the "
                "folder to rerun everything"
            )
        atomic_write_text(recorded, base)
    # The versions that made the rows, so the tables can be regenerated from the folder.
    atomic_write_text(out / PROVENANCE, json.dumps(provenance(), indent=2) + "\n")


@contextlib.contextmanager
def _lock(out: Path):
    """OUT/.results.lock, flock'ed (exclusive, not waiting) while a study writes OUT, with
    its pid inside: a second study into the folder is refused (RunnerError), instead of
    both appending the same rows. The kernel releases the lock when the process dies."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(out / LOCK, "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            pid = f.read().strip() or "?"
            raise RunnerError(
                f"{out / RESULTS} is being written by another study (pid {pid}); wait "
                "for it to end, or use another output folder"
            ) from None
        except OSError:  # a file system without locks: run unlocked, as before
            yield
            return
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        _LOCKS.add(f.fileno())
        try:
            yield
        finally:
            _LOCKS.discard(f.fileno())


def run_jobs(
    jobs: list[Job],
    out_dir: str | Path,
    *,
    worker=simulation_row,
    columns=SIMULATION_ROW,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
    progress: bool = True,
    copies: dict[str, str] | None = None,
) -> Outcome:
    """Runs the jobs OUT/results.csv lacks, appending each row as it finishes; returns
    every job's row.

    worker(*scenarios, *job.args) -> row dict with `status`, `message` and `columns`; it
    must be importable by the workers (a module-level function). Every job has the same
    label columns. workers: local processes (ignored with `scheduler`, a Dask scheduler
    address or "local:N"). retry_failed: rerun the jobs whose row says failed (usually
    deterministic, e.g. an invalid value; a worker killed from outside is not).
    copies: name → text of files to write in OUT (a sweep's copy of its file), written
    with OUT/scenarios/ once every check has passed: a refused study writes nothing,
    but OUT itself and its lock file.

    SIGINT or SIGTERM stop it (KeptInterrupt, its message one line saying how many of
    the study's rows the table holds); another study writing OUT is a RunnerError.
    """
    if len({j.key for j in jobs}) != len(jobs):
        raise RunnerError("two jobs have the same labels and scenarios")
    check_count("--workers", workers)
    if scheduler:
        check_scheduler(scheduler)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    given = (jobs, out, worker, columns, workers, scheduler, retry_failed, progress, copies or {})
    with _signals_as_interrupts(), _lock(out):
        try:
            return _run_jobs(*given)
        except KeyboardInterrupt:  # before, during or after the runs: count what is kept
            with _signals_held():
                table = out / RESULTS
                in_table = {r["run_id"] for r in read_results(table, warn=False)[1]}
                kept = len({j.key for j in jobs} & in_table)
                rest = "the same command runs the rest" if kept < len(jobs) else "none is missing"
                raise KeptInterrupt(
                    f"interrupted: {kept} of {len(jobs)} rows are in {table}; {rest}"
                ) from None


def _labelled_as_their_jobs(rows: list[dict], jobs, path: Path) -> list[dict]:
    """The rows whose label cells are their job's (a hand edit, a swept value turned
    into `abc`, is dropped with a warning, and its run runs again)."""
    labels_of = {j.key: {k: text_cell(v) for k, v in j.labels} for j in jobs}
    kept = []
    for row in rows:
        wanted = labels_of.get(row["run_id"], {})
        edited = next((k for k, v in wanted.items() if row.get(k) != v), None)
        if edited is None:
            kept.append(row)
            continue
        print(
            f"warning: {path}: run {row['run_id']} dropped (its {edited} is "
            f"{one_line(row[edited])[:40]!r}, its run's {wanted[edited]!r}); its run runs again",
            file=sys.stderr,
        )
    return kept


def _run_jobs(
    jobs, out, worker, columns, workers, scheduler, retry_failed, progress, copies
) -> Outcome:
    labels = [name for name, _ in jobs[0].labels] if jobs else []
    path = out / RESULTS
    head = header(labels, columns)
    existing, rows, dropped = read_results(path)
    if existing is not None and existing != head:
        raise RunnerError(
            f"{path}: its columns ({', '.join(existing)}) are not this study's "
            f"({', '.join(head)}); use another output folder or move the file"
        )
    if retry_failed and any(r["status"] == "failed" for r in rows):
        rows, dropped = [r for r in rows if r["status"] != "failed"], True
    kept = _labelled_as_their_jobs(rows, jobs, path)
    rows, dropped = kept, dropped or len(kept) < len(rows)
    _check_scenarios(jobs, out, has_rows=bool(rows))
    for name, text in copies.items():
        atomic_write_text(out / name, text)
    if dropped:
        write_table(path, head, rows)
    done = {r["run_id"] for r in rows}
    todo = [j for j in jobs if j.key not in done]
    if todo and scheduler:
        probe_scheduler(scheduler)
    executed = dict.fromkeys(STATUSES, 0)
    bar = Progress(len(todo), enabled=progress)
    writer = ResultsWriter(path, head)

    def task(job: Job):
        scenarios = _load(job)
        return scenarios if isinstance(scenarios, dict) else (_call, worker, scenarios, job.args)

    def record(job: Job, row: dict) -> None:
        writer.write(job, row)
        executed[row["status"]] += 1
        bar.update(row["status"])

    where, start = "", time.perf_counter()
    try:
        if todo:
            where = _execute(todo, task, workers, scheduler, record)
    except KeyboardInterrupt:
        with _signals_held():
            writer.close()
            bar.close()
        raise
    finally:
        elapsed = time.perf_counter() - start if todo else 0.0
        writer.close()
        bar.close()
    by_key = {r["run_id"]: r for r in read_results(path)[1]}
    return Outcome(
        rows=[decoded(by_key[j.key], labels) for j in jobs if j.key in by_key],
        skipped=len(jobs) - len(todo),
        executed_counts=executed,
        elapsed=elapsed,
        workers=where,
        path=path,
    )


def simulate_scenarios(specs: list[tuple[str, list[str]]], workers: int = 1) -> list:
    """SimulationResults (logs included) of a handful of (scenario, overrides), in order:
    in this process with workers=1, else on the runner's worker processes. No table; a
    bad override raises ScenarioError, a run that raises or kills its process
    RunnerError."""
    from contour_tracking.diagrams.build import simulate

    jobs = [job({"index": i}, spec) for i, spec in enumerate(specs)]
    if workers == 1:
        return [simulate(*_load_or_raise(j)) for j in jobs]
    results = {}

    def record(j: Job, value) -> None:
        results[j.key] = value

    _execute(jobs, lambda j: (simulate, *_load_or_raise(j)), workers, None, record)
    for j, spec in zip(jobs, specs, strict=True):
        if isinstance(results[j.key], dict):
            raise RunnerError(f"{spec[0]} {list(spec[1])}: {results[j.key]['message']}")
    return [results[j.key] for j in jobs]


def _load_or_raise(job: Job) -> tuple:
    return tuple(load_scenario(name, list(overrides)) for name, overrides in job.specs)


def judged_row(result, metrics: dict) -> dict:
    """result_row and the stability verdict (STABILITY_ROW), for the derivative study and
    the calibration."""
    diverged = result.diverged is not None
    judged = stability(result.logs, metrics, diverged=diverged)
    return {**result_row(result, metrics), **metrics_row(judged, STABILITY_ROW)}
