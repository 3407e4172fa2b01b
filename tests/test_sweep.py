"""Sweeps: parallel = series, failures recorded, resume, worker death, Dask, the file's errors.

Runs are 1 s of the thesis scenario: first contact comes at about 0.22 s, so the metrics
window (from 0.5 s after contact) holds about 0.28 s of samples and every metric exists.
"""

import csv
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import WALL_TIME, compute_metrics
from contour_tracking.diagrams.scenario import load_scenario, scenario_to_yaml
from contour_tracking.diagrams.studies import runner
from contour_tracking.diagrams.studies import sweep as sw
from contour_tracking.diagrams.studies.progress import Progress
from contour_tracking.diagrams.studies.results_table import RESULTS, RUN_TIME
from contour_tracking.systems.fuzzy_tuner import FuzzyTunerParameters

CONSTANT = "feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"
FUZZY = "feedforward=!FuzzyTunerParameters {}"
STIFFNESSES = [1e4, 3e4, 1e5, 2e5]  # N/m; 3e5 still bounces at 1 s
COMPARED = [m for m in sw.METRICS if m not in (WALL_TIME, RUN_TIME)]  # not timings

SWEEP_TEXT = f"""\
scenario: thesis_ch4
common: ["duration=1"]
variants:
  constant: ["{CONSTANT}"]
  fuzzy: ["{FUZZY}"]
grid:
  wall.k_wall: [{", ".join(repr(k) for k in STIFFNESSES)}]
plot: {{x: wall.k_wall, y: "force_error_rms [N]", log_x: true}}
"""
COUNTER = "CONTOUR_TEST_SWEEP_COUNTER"  # a file each counting worker appends a line to


def eight_runs() -> sw.Sweep:
    return sw.sweep_from_yaml(SWEEP_TEXT)


def rows_of(out: Path) -> list[dict]:
    with open(out / RESULTS, newline="") as f:
        return list(csv.DictReader(f))


def by_id(rows: list[dict]) -> dict[str, dict]:
    ids = [r["run_id"] for r in rows]
    assert len(ids) == len(set(ids)), "a run appears twice in the table"
    return {r["run_id"]: r for r in rows}


# Workers for the tests: module level, so that the pool's processes find them by name.


def counting_worker(scenario) -> dict:
    with open(os.environ[COUNTER], "a") as f:
        f.write(f"{scenario.wall.k_wall}\n")
    return runner.simulation_row(scenario)


def raising_worker(scenario) -> dict:
    if scenario.wall.k_wall == 3e4:
        raise ValueError("refusing k_wall = 3e4 on purpose")
    return runner.simulation_row(scenario)


def dying_worker(scenario) -> dict:
    if scenario.wall.k_wall == 3e4 and isinstance(scenario.feedforward, FuzzyTunerParameters):
        os._exit(7)  # the process dies without a word, as a segfault or the OOM killer does
    return runner.simulation_row(scenario)


def executed(counter: Path) -> int:
    return len(counter.read_text().splitlines()) if counter.exists() else 0


@pytest.fixture(scope="module")
def in_series(tmp_path_factory) -> dict[str, dict]:
    out = tmp_path_factory.mktemp("series")
    summary = sw.run_sweep(eight_runs(), out, workers=1, progress=False, plot=False)
    assert summary.executed == 8
    return by_id(rows_of(out))


def test_the_series_rows_are_real_runs(in_series):
    assert len(in_series) == 8
    assert {r["status"] for r in in_series.values()} == {"ok"}
    # Different stiffnesses and feedforwards give different force errors (not one number
    # copied into every row).
    assert len({r["force_error_rms [N]"] for r in in_series.values()}) == 8
    # One row against the run simulated here directly.
    row = next(
        r for r in in_series.values() if r["variant"] == "fuzzy" and r["wall.k_wall"] == "100000"
    )
    logs = simulate(load_scenario("thesis_ch4", ["duration=1", FUZZY, "wall.k_wall=1e5"])).logs
    metrics = compute_metrics(logs)
    assert float(row["force_error_rms [N]"]) == metrics["normal_force_error"]["rms"]
    assert float(row["F_N_min [N]"]) == metrics["normal_force"]["min"]
    assert float(row["tangential_error_max [m]"]) == metrics["tangential_position_error"]["max"]
    assert float(row["first_contact [s]"]) == metrics["first_contact_time"]


def test_eight_runs_on_two_workers_equal_the_same_runs_in_series(in_series, tmp_path):
    summary = sw.run_sweep(eight_runs(), tmp_path, workers=2, progress=False)
    assert summary.executed == 8 and summary.counts["ok"] == 8
    parallel = by_id(rows_of(tmp_path))
    assert parallel.keys() == in_series.keys()
    for run_id, row in parallel.items():
        for name in COMPARED:
            assert row[name] == in_series[run_id][name], (run_id, name)  # exactly equal
    assert (tmp_path / sw.FIGURE).stat().st_size > 0


def test_an_invalid_value_fails_its_run_only(tmp_path):
    # elbow_sign is an int: 1.5 is refused when that run loads its scenario.
    sweep = sw.sweep_from_yaml(
        'scenario: thesis_ch4\ncommon: ["duration=1"]\ngrid: {start.elbow_sign: [-1, 1.5]}\n'
    )
    summary = sw.run_sweep(sweep, tmp_path, workers=2, progress=False)
    rows = {r["start.elbow_sign"]: r for r in rows_of(tmp_path)}
    assert rows["-1"]["status"] == "ok" and rows["-1"]["force_error_rms [N]"] != ""
    assert rows["1.5"]["status"] == "failed"
    assert "start.elbow_sign" in rows["1.5"]["message"]
    assert rows["1.5"]["force_error_rms [N]"] == ""
    assert summary.counts == {
        "ok": 1,
        "never_touched": 0,
        "lost_contact": 0,
        "diverged": 0,
        "failed": 1,
    }


def test_a_diverging_run_is_recorded_with_when_and_why(tmp_path):
    # A force P gain 100 times the thesis's drives the tool through the wall at once.
    sweep = sw.sweep_from_yaml(
        'scenario: thesis_ch4\ncommon: ["duration=1"]\ngrid: {controller.k_Pf: [2, 200]}\n'
    )
    summary = sw.run_sweep(sweep, tmp_path, workers=2, progress=False)
    rows = {r["controller.k_Pf"]: r for r in rows_of(tmp_path)}
    assert rows["2"]["status"] == "ok"
    assert rows["200"]["status"] == "diverged"
    assert "diverged at t =" in rows["200"]["message"]
    assert summary.counts == {
        "ok": 1,
        "never_touched": 0,
        "lost_contact": 0,
        "diverged": 1,
        "failed": 0,
    }


def test_a_worker_that_raises_is_recorded_and_the_sweep_goes_on(tmp_path):
    summary = sw.run_sweep(
        eight_runs(), tmp_path, workers=2, worker=raising_worker, progress=False
    )
    rows = rows_of(tmp_path)
    assert len(rows) == 8
    failed = [r for r in rows if r["status"] == "failed"]
    assert {r["wall.k_wall"] for r in failed} == {"30000"} and len(failed) == 2
    assert all("refusing k_wall = 3e4 on purpose" in r["message"] for r in failed)
    assert summary.counts["ok"] == 6


def test_a_worker_process_that_dies_fails_only_its_run(tmp_path):
    summary = sw.run_sweep(eight_runs(), tmp_path, workers=2, worker=dying_worker, progress=False)
    rows = rows_of(tmp_path)
    assert len(rows) == 8
    failed = [r for r in rows if r["status"] == "failed"]
    assert [(r["variant"], r["wall.k_wall"]) for r in failed] == [("fuzzy", "30000")]
    assert "died" in failed[0]["message"]
    # The run that shared the pool with it when it died was rerun, not blamed.
    assert summary.counts["ok"] == 7


def test_a_rerun_runs_nothing_and_after_truncation_only_the_missing_runs(tmp_path, monkeypatch):
    counter = tmp_path / "counter.txt"
    monkeypatch.setenv(COUNTER, str(counter))
    out = tmp_path / "out"
    sw.run_sweep(eight_runs(), out, workers=2, worker=counting_worker, progress=False)
    assert executed(counter) == 8 and len(rows_of(out)) == 8

    again = sw.run_sweep(eight_runs(), out, workers=2, worker=counting_worker, progress=False)
    assert executed(counter) == 8 and len(rows_of(out)) == 8
    assert again.executed == 0 and again.skipped == 8

    path = out / RESULTS
    lines = path.read_text().splitlines(keepends=True)
    kept = lines[: 1 + 4]  # the header and half the rows
    path.write_text("".join(kept))
    missing = set(by_id(rows_of(tmp_path / "out")).keys())
    after = sw.run_sweep(eight_runs(), out, workers=2, worker=counting_worker, progress=False)
    assert after.executed == 4 and executed(counter) == 12
    rows = by_id(rows_of(out))
    assert len(rows) == 8 and missing <= rows.keys()
    assert {r.key for r in sw.plan_runs(eight_runs())} == rows.keys()


def test_a_row_cut_short_by_an_interruption_is_run_again(tmp_path, monkeypatch):
    counter = tmp_path / "counter.txt"
    monkeypatch.setenv(COUNTER, str(counter))
    sw.run_sweep(eight_runs(), tmp_path, workers=2, worker=counting_worker, progress=False)
    path = tmp_path / RESULTS
    text = path.read_text()
    path.write_text(text[: len(text) - 40])  # the last row loses its end and its newline
    summary = sw.run_sweep(
        eight_runs(), tmp_path, workers=2, worker=counting_worker, progress=False
    )
    assert summary.executed == 1 and executed(counter) == 9
    rows = by_id(rows_of(tmp_path))
    assert len(rows) == 8 and {r["status"] for r in rows.values()} == {"ok"}


def test_failed_runs_count_as_done_unless_retried(tmp_path):
    sw.run_sweep(eight_runs(), tmp_path, workers=2, worker=raising_worker, progress=False)
    again = sw.run_sweep(eight_runs(), tmp_path, workers=2, progress=False)
    assert again.executed == 0 and again.counts["failed"] == 2
    retried = sw.run_sweep(eight_runs(), tmp_path, workers=2, retry_failed=True, progress=False)
    assert retried.executed == 2 and retried.counts == {
        "ok": 8,
        "never_touched": 0,
        "lost_contact": 0,
        "diverged": 0,
        "failed": 0,
    }
    assert len(rows_of(tmp_path)) == 8  # the failed rows were replaced, not kept beside


def test_a_table_made_with_another_scenario_is_not_reused(tmp_path):
    scenario = tmp_path / "my_scenario.yaml"
    scenario.write_text("friction: {Fc1: 0.5, Fc2: 0.4}\n")
    text = f'scenario: {scenario}\ncommon: ["duration=1"]\ngrid: {{wall.k_wall: [1e4, 1e5]}}\n'
    out = tmp_path / "out"
    assert sw.run_sweep(sw.sweep_from_yaml(text), out, progress=False).executed == 2
    # Same name, same overrides, same run ids: but the file now says something else.
    scenario.write_text("friction: {Fc1: 2.0, Fc2: 0.4}\n")
    with pytest.raises(runner.RunnerError, match="Fc1"):
        sw.run_sweep(sw.sweep_from_yaml(text), out, progress=False)
    assert len(rows_of(out)) == 2
    fresh = sw.run_sweep(sw.sweep_from_yaml(text), tmp_path / "fresh", progress=False)
    assert fresh.executed == 2


def test_run_ids_follow_the_runs_not_their_order():
    ids = {r.key for r in sw.plan_runs(eight_runs())}
    assert len(ids) == 8 and ids == {r.key for r in sw.plan_runs(eight_runs())}
    longer = sw.sweep_from_yaml(SWEEP_TEXT.replace("[10000.0,", "[3000.0, 10000.0,"))
    longer_ids = {r.key for r in sw.plan_runs(longer)}
    assert ids < longer_ids and len(longer_ids) == 10  # old runs keep their ids
    changed = sw.sweep_from_yaml(SWEEP_TEXT.replace("duration=1", "duration=2"))
    assert not ids & {r.key for r in sw.plan_runs(changed)}


def test_a_random_sweep_is_reproducible_and_log_uniform():
    text = """\
scenario: thesis_ch4
random: {wall.k_wall: [1e4, 1e6], friction.Fc1: [0, 2]}
samples: 400
seed: 7
log_scale: [wall.k_wall]
"""
    points = sw.points(sw.sweep_from_yaml(text))
    assert points == sw.points(sw.sweep_from_yaml(text))
    assert points != sw.points(sw.sweep_from_yaml(text.replace("seed: 7", "seed: 8")))
    k = [p["wall.k_wall"] for p in points]
    fc = [p["friction.Fc1"] for p in points]
    assert 1e4 <= min(k) and max(k) <= 1e6 and 0 <= min(fc) and max(fc) <= 2
    # Log-uniform: half below the geometric mean 1e5 (uniform would put 9 % there).
    assert 0.4 < sum(v < 1e5 for v in k) / len(k) < 0.6
    # Friction is uniform: half below 1 N·m.
    assert 0.4 < sum(v < 1.0 for v in fc) / len(fc) < 0.6


def test_the_figure_leaves_a_failed_run_out():
    sweep = eight_runs()
    rows = []
    for run in sw.plan_runs(sweep):
        labels = dict(run.labels)
        k = labels["wall.k_wall"]
        failed = labels["variant"] == "fuzzy" and k == "30000"
        rows.append(
            {
                "run_id": run.key,
                "variant": labels["variant"],
                "wall.k_wall": k,
                "status": "failed" if failed else "ok",
                "force_error_rms [N]": None if failed else float(k) / 1e4,
            }
        )
    ax = sw.plot_figure(rows, sweep).axes[0]
    fuzzy = next(line for line in ax.lines if line.get_label() == "fuzzy")
    assert list(fuzzy.get_xdata()) == STIFFNESSES
    y = list(fuzzy.get_ydata())
    assert math.isnan(y[1]) and y[0] == 1.0 and y[3] == 20.0


def test_progress_prints_every_five_percent_off_a_terminal():
    import io

    stream = io.StringIO()
    bar = Progress(40, stream=stream)
    for _ in range(40):
        bar.update("ok")
    lines = stream.getvalue().splitlines()
    assert len(lines) == 21  # 0 %, 5 %, …, 100 %
    assert lines[-1].split("]")[1].startswith(" 40/40 runs") and "ETA 0s" in lines[-1]


@pytest.mark.parametrize(
    "text, names",
    [
        ("scenario: thesis_ch4\ngrid: {wall.k_wall: [1e4, stiff]}\n", "grid.wall.k_wall[1]"),
        ("scenario: thesis_ch4\ngrids: {wall.k_wall: [1e4]}\n", "grids: unknown key"),
        (
            f'scenario: thesis_ch4\nvariants: {{fuzzy: "{FUZZY}"}}\ngrid: {{duration: [1]}}\n',
            "variants.fuzzy: expected a list",
        ),
        ("scenario: thesis_ch4\ngrid: {wall.k_wall: [1e4]}\nplot: {x: wall.k_wal}\n", "plot.x"),
        ("scenario: thesis_ch4\ngrid: {wall.k_wall: [1e4]}\nplot: {y: rms}\n", "plot.y"),
        ("scenario: thesis_ch4\ngrid: {wall.k_wal: [1e4]}\n", "grid.wall.k_wal"),
        (
            "scenario: thesis_ch4\nvariants: {a: [wall.k_wal=1]}\ngrid: {duration: [1]}\n",
            "variants.a",
        ),
        (
            "scenario: thesis_ch4\ngrid: {duration: [1]}\nrandom: {duration: [1, 2]}\n",
            "give exactly one",
        ),
        (
            "scenario: thesis_ch4\nrandom: {wall.k_wall: [0, 1e6]}\nsamples: 3\n"
            "log_scale: [wall.k_wall]\n",
            "random.wall.k_wall: log_scale",
        ),
        ("scenario: thesis_ch5\ngrid: {duration: [1]}\n", "scenario: unknown scenario"),
        ("scenario: thesis_ch4\ngrid: {duration: [1, 1]}\n", "grid.duration: repeated"),
    ],
)
def test_the_sweep_files_errors_name_the_file_and_the_field(tmp_path, text, names):
    path = tmp_path / "bad_sweep.yaml"
    path.write_text(text)
    with pytest.raises(sw.SweepError) as error:
        sw.load_sweep(path)
    assert str(path) in str(error.value) and names in str(error.value)


def test_the_command_reports_a_bad_sweep_file_with_exit_code_2(tmp_path, capsys):
    from contour_tracking.diagrams.cli import main

    path = tmp_path / "bad_sweep.yaml"
    path.write_text("scenario: thesis_ch4\ngrid: {wall.k_wall: [1e4, stiff]}\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    assert "grid.wall.k_wall[1]" in capsys.readouterr().err


def test_the_same_sweep_on_a_local_dask_cluster_gives_the_same_rows(in_series, tmp_path):
    pytest.importorskip("distributed")
    path = tmp_path / "eight_runs.yaml"
    path.write_text(SWEEP_TEXT)
    out = tmp_path / "out"
    # In its own process, so that the cluster's threads never meet this process's forks.
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "contour_tracking.diagrams.cli",
            "sweep",
            str(path),
            "--out",
            str(out),
        ]
        + ["--dask-local", "2"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "Dask at" in done.stdout and "8 ok" in done.stdout
    on_dask = by_id(rows_of(out))
    assert on_dask.keys() == in_series.keys()
    for run_id, row in on_dask.items():
        for name in COMPARED:
            assert row[name] == in_series[run_id][name], (run_id, name)
    assert (out / sw.SWEEP_COPY).read_text() == SWEEP_TEXT


def test_ctrl_c_stops_a_sweep_keeping_finished_rows_and_a_rerun_completes_it(tmp_path):
    # Ctrl-C reaches the whole process group, workers included, as a terminal sends it.
    plan = tmp_path / "plan.yaml"
    plan.write_text(
        'scenario: thesis_ch3\ncommon: ["duration=10"]\n'
        "grid: {wall.k_wall: [1e4, 2e4, 3e4, 4e4, 5e4, 6e4]}\n"
    )
    out = tmp_path / "out"
    command = [
        sys.executable,
        "-m",
        "contour_tracking.diagrams.cli",
        "sweep",
        str(plan),
        "--out",
        str(out),
        "--workers",
        "1",
    ]
    process = subprocess.Popen(command, start_new_session=True, stderr=subprocess.PIPE)
    results = out / RESULTS
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not results.is_file() or len(rows_of(out)) < 1):
        time.sleep(0.05)
    os.killpg(process.pid, signal.SIGINT)
    assert process.wait(timeout=30) == 130
    kept = rows_of(out)
    assert 1 <= len(kept) < 6 and all(r["status"] == "ok" for r in kept)
    assert subprocess.run(command, capture_output=True).returncode == 0
    assert len(rows_of(out)) == 6


def test_the_folder_records_the_scenario_and_the_versions(tmp_path):
    sw.run_sweep(
        sw.sweep_from_yaml(
            'scenario: thesis_ch3\ncommon: ["duration=0.5"]\ngrid: {wall.k_wall: [1e5]}\n'
        ),
        tmp_path,
        workers=1,
        progress=False,
        plot=False,
    )
    saved = (tmp_path / "scenarios" / "thesis_ch3.yaml").read_text()
    assert saved == scenario_to_yaml(load_scenario("thesis_ch3"))
    versions = json.loads((tmp_path / "provenance.json").read_text())
    assert versions["drake_version"].startswith("1.") and versions["project_version"]


def test_runs_that_leave_or_never_reach_the_wall_say_so(tmp_path):
    # At 3e5 N/m the tool is still bouncing after 1 s; sampling every 10 ms it never
    # reaches the wall at all. Neither is `ok`.
    sweep = sw.sweep_from_yaml(
        'scenario: thesis_ch3\ncommon: ["duration=1"]\n'
        "grid: {wall.k_wall: [1e5, 3e5], controller.period: [0.002, 0.01]}\n"
    )
    sw.run_sweep(sweep, tmp_path, workers=2, progress=False, plot=False)
    status = {
        (float(r["wall.k_wall"]), float(r["controller.period"])): r for r in rows_of(tmp_path)
    }
    assert status[(1e5, 0.002)]["status"] == "ok"
    assert status[(3e5, 0.002)]["status"] == "lost_contact"
    assert status[(3e5, 0.002)]["message"] == "the first-contact bouncing never ends"
    assert int(status[(3e5, 0.002)]["lift_offs"]) > 5
    assert status[(1e5, 0.01)]["status"] == "never_touched"
    assert status[(1e5, 0.01)]["first_contact [s]"] == ""


def test_a_huge_grid_is_refused_by_its_size_before_anything_is_listed():
    values = "[" + ", ".join(str(i) for i in range(1, 101)) + "]"
    text = (
        "scenario: thesis_ch3\n"
        f"grid: {{wall.k_wall: {values}, friction.Fc1: {values}, friction.Fc2: {values}}}\n"
    )
    with pytest.raises(sw.SweepError, match=r"grid: 1000000 runs \(1000000 points × 1 variants\)"):
        sw.sweep_from_yaml(text)
    with pytest.raises(sw.SweepError, match="samples: 200000 runs"):
        sw.sweep_from_yaml(
            "scenario: thesis_ch3\nrandom: {wall.k_wall: [1, 2]}\nsamples: 200000\n"
        )


@pytest.mark.parametrize(
    "arguments, refusal",
    [
        (["--scheduler", "not a url"], "--scheduler 'not a url': not a Dask scheduler address"),
        (["--dask-local", "0"], "--dask-local = 0: must be >= 1"),
        (["--dask-local", "-3"], "--dask-local = -3: must be >= 1"),
        (["--workers", "0"], "--workers = 0: must be >= 1"),
    ],
)
def test_a_sweep_refused_by_its_arguments_writes_nothing(tmp_path, capsys, arguments, refusal):
    from contour_tracking.diagrams.cli import main

    path = tmp_path / "plan.yaml"
    path.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01]}\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), *arguments]) == 2
    err = capsys.readouterr().err
    assert refusal in err and "local:" not in err  # the option and value as given
    assert not out.exists()


def test_a_sweep_refused_by_another_writing_its_folder_leaves_the_folder_unchanged(
    tmp_path, capsys
):
    import fcntl

    from contour_tracking.diagrams.cli import main

    path = tmp_path / "plan.yaml"
    path.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01]}\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / sw.SWEEP_COPY).write_text("the running sweep's file\n")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    with open(out / runner.LOCK, "a+") as held:  # as the running sweep holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        before[runner.LOCK] = b""
        assert main(["sweep", str(path), "--out", str(out), "--workers", "1"]) == 2
    assert "is being written by another study" in capsys.readouterr().err
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_slices_keep_a_plane_and_an_axis_of_the_grid():
    text = (
        "scenario: thesis_ch3\ngrid: {loop.delay_samples: [0, 1, 2], "
        "loop.actuator_bandwidth: [0, 50], loop.encoder_counts: [0, 4096, 16384]}\n"
        "slices: [[loop.delay_samples, loop.actuator_bandwidth], [loop.encoder_counts]]\n"
    )
    sweep = sw.sweep_from_yaml(text)
    got = [tuple(p.values()) for p in sw.points(sweep)]
    plane = [(d, f, 0) for d in (0, 1, 2) for f in (0, 50)]
    assert sorted(got) == sorted(plane + [(0, 0, 4096), (0, 0, 16384)])  # 8 of 18
    with pytest.raises(sw.SweepError, match=r"slices\[0\]"):
        sw.sweep_from_yaml(text.replace("[[loop.delay_samples,", "[[loop.delay,"))


def test_controllers_run_every_variant_with_the_controller_files_gains():
    from contour_tracking.diagrams.studies.benchmark import load_controllers

    text = (
        "scenario: thesis_ch3\ncontrollers: [parallel, hybrid_fuzzy]\n"
        "variants: {a: [duration=1], b: []}\ngrid: {duration: [1]}\n"
    )
    variants = sw.sweep_variants(sw.sweep_from_yaml(text))
    tuned = load_controllers()
    assert variants == {
        "parallel-a": [*tuned["parallel"], "duration=1"],
        "parallel-b": tuned["parallel"],
        "hybrid_fuzzy-a": [*tuned["hybrid_fuzzy"], "duration=1"],
        "hybrid_fuzzy-b": tuned["hybrid_fuzzy"],
    }
    with pytest.raises(sw.SweepError, match="controllers: unknown nope"):
        sw.sweep_from_yaml(text.replace("parallel,", "nope,"))
