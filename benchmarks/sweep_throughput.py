"""Sweep throughput (runs per minute): in series against 2 local workers, same runs.

    .venv/bin/python benchmarks/sweep_throughput.py [--duration 3] [--points 6] [--dask]

The runs are thesis_ch4 with constant and fuzzy feedforward at `points` wall stiffnesses
from 1e4 to 1e6 N/m (2 × points runs of `duration` simulated seconds). Each way is timed
once, from the call to its return, into a fresh folder: in-process (run_one in a loop,
no pool: the floor), run_sweep with workers=1 (series, one worker process), with
workers=2, and with --dask on a local Dask cluster of 2 processes (its start-up
included). Per-run overhead is split into the part inside the worker (load, build,
metrics: run_time − wall_time) and the rest (pool, table, progress: elapsed − Σ
run_time). One measurement each, no median: these machines are noisy, so run it twice.
"""

import argparse
import statistics
import tempfile
import time

import numpy as np

from contour_tracking.diagrams.metrics import WALL_TIME
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.results_table import RUN_TIME
from contour_tracking.diagrams.studies.runner import simulation_row
from contour_tracking.diagrams.studies.sweep import Sweep, plan_runs, run_sweep


def make_sweep(duration: float, points: int) -> Sweep:
    return Sweep(
        scenario="thesis_ch4",
        common=[f"duration={duration:g}"],
        variants={
            "constant": ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"],
            "fuzzy": ["feedforward=!FuzzyTunerParameters {}"],
        },
        grid={"wall.k_wall": [float(k) for k in np.geomspace(1e4, 1e6, points)]},
    )


def time_in_process(sweep: Sweep) -> tuple[float, list[dict]]:
    """The same runs in a plain loop in this process: no runner, no table."""
    rows, start = [], time.perf_counter()
    for run in plan_runs(sweep):
        for name, overrides in run.specs:
            begun = time.perf_counter()
            row = simulation_row(load_scenario(name, list(overrides)))
            rows.append({**row, RUN_TIME: time.perf_counter() - begun})
    return time.perf_counter() - start, rows


def time_sweep(sweep: Sweep, **how) -> tuple[float, list[dict]]:
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        outcome = run_sweep(sweep, out, progress=False, plot=False, **how)
        elapsed = time.perf_counter() - start
    assert outcome.executed == len(outcome.rows), outcome.text()
    return elapsed, outcome.rows


def report(name: str, elapsed: float, rows: list[dict], workers: int) -> dict:
    n = len(rows)
    run_time = [float(r[RUN_TIME]) for r in rows]
    wall_time = [float(r[WALL_TIME]) for r in rows]
    not_ok = sum(r["status"] != "ok" for r in rows)
    line = {
        "runs": n,
        "elapsed_s": elapsed,
        "runs_per_min": 60.0 * n / elapsed,
        "mean_simulation_s": statistics.fmean(wall_time),
        "mean_in_worker_overhead_s": statistics.fmean(run_time) - statistics.fmean(wall_time),
        "outside_worker_per_run_s": (elapsed * workers - sum(run_time)) / n,
    }
    print(
        f"{name:<22} {n} runs in {elapsed:6.2f} s: {line['runs_per_min']:6.1f} runs/min; "
        f"per run: simulation {line['mean_simulation_s']:.3f} s, in-worker overhead "
        f"{line['mean_in_worker_overhead_s'] * 1e3:.0f} ms, outside the worker "
        f"{line['outside_worker_per_run_s'] * 1e3:.0f} ms per worker-slot"
        + (f"  ({not_ok} not ok)" if not_ok else "")
    )
    return line


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=3.0, help="simulated s per run")
    parser.add_argument("--points", type=int, default=6, help="wall stiffnesses (× 2 variants)")
    parser.add_argument("--dask", action="store_true", help="also on a local Dask cluster")
    args = parser.parse_args(argv)
    sweep = make_sweep(args.duration, args.points)
    print(f"{2 * args.points} runs of thesis_ch4, {args.duration:g} s simulated each")
    results = {"in-process loop": report("in-process loop", *time_in_process(sweep), 1)}
    results["series (1 worker)"] = report("series (1 worker)", *time_sweep(sweep, workers=1), 1)
    results["2 workers"] = report("2 workers", *time_sweep(sweep, workers=2), 2)
    if args.dask:
        results["Dask local:2"] = report(
            "Dask local:2", *time_sweep(sweep, scheduler="local:2"), 2
        )
    ratio = results["2 workers"]["runs_per_min"] / results["series (1 worker)"]["runs_per_min"]
    print(f"2 workers / series: {ratio:.2f}x the throughput")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
