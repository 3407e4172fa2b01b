"""The benchmark (diagrams/studies/benchmark.py) end to end on a two-case, two-controller
suite, and the tuning procedure's pieces (diagrams/studies/tuning.py)."""

import json
import math
import re

import numpy as np
import pytest

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.studies import benchmark, tuning
from contour_tracking.systems.parallel_controller import ParallelControllerParameters

SUITE = """
cases:
  line: {scenario: thesis_ch3, overrides: ["duration=3"]}
  disc: {scenario: circle_convex, overrides: ["duration=3"]}
controllers: [hybrid_constant, parallel]
"""


@pytest.fixture(scope="module")
def ran(tmp_path_factory):
    folder = tmp_path_factory.mktemp("benchmark")
    suite = folder / "suite.yaml"
    suite.write_text(SUITE)
    rows = benchmark.run_benchmark(suite, folder / "out", workers=1, progress=False)
    return suite, folder / "out", rows


def _tables(text: str) -> dict[str, list[dict]]:
    """Each per-case table of leaderboard.md: case → rows of {heading: cell}."""
    tables, case, head = {}, None, None
    for line in text.splitlines():
        if line.startswith("### "):
            case, head = line[4:], None
        elif case and line.startswith("| rank "):
            head = [c.strip() for c in line.strip("|").split("|")]
        elif case and head and line.startswith("| ") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            tables.setdefault(case, []).append(dict(zip(head, cells, strict=True)))
    return tables


def test_the_leaderboard_shows_each_runs_own_metrics(ran):
    _, out, rows = ran
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    tables = _tables((out / "leaderboard.md").read_text())
    assert set(tables) == {"line", "disc"}
    for case, table in tables.items():
        assert [row["controller"] for row in table] != []
        errors = []
        for row in table:
            metrics = json.loads(
                (out / "runs" / case / row["controller"] / "metrics.json").read_text()
            )
            for column, heading in benchmark.SHOWN:
                recorded = metrics["row"].get(column, metrics.get(column.split(" [")[0]))
                if isinstance(recorded, float):
                    assert float(row[heading]) == pytest.approx(recorded, rel=1e-3), heading
                elif recorded is None:
                    assert row[heading] == "—", heading
                else:
                    assert row[heading] == str(recorded), heading
            errors.append(float(row["F error RMS [N]"]))
        # Ranked by the force error, best first.
        assert errors == sorted(errors)
        assert [int(row["rank"]) for row in table] == list(range(1, len(table) + 1))
        assert (out / f"fig_{case}.png").stat().st_size > 10_000


def test_the_effort_columns_are_the_logs_by_hand(ran):
    _, out, _ = ran
    folder = out / "runs" / "disc" / "parallel"
    logs, metrics = read_log(folder / "log.npz"), json.loads((folder / "metrics.json").read_text())
    window = logs["t"] >= metrics["window"][0]
    tau = logs["tau"][window]
    assert metrics["torque_effort"] == pytest.approx(np.sum(tau**2) * 0.002, rel=1e-12)
    assert metrics["torque_chattering"] == pytest.approx(np.abs(np.diff(tau, axis=0)).sum())


def test_a_rerun_is_bit_identical(ran, tmp_path):
    suite, out, rows = ran
    again = benchmark.run_benchmark(suite, tmp_path, workers=2, progress=False)
    timing = {"wall_time [s]", "run_time [s]"}
    for first, second in zip(rows, again, strict=True):
        assert {k: v for k, v in first.items() if k not in timing} == {
            k: v for k, v in second.items() if k not in timing
        }
    for case in ("line", "disc"):
        for controller in ("hybrid_constant", "parallel"):
            a = read_log(out / "runs" / case / controller / "log.npz")
            b = read_log(tmp_path / "runs" / case / controller / "log.npz")
            for name in a:
                np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_a_run_that_cannot_run_ranks_last_and_says_why():
    rows = [
        {"case": "c", "controller": "a", "status": "ok", benchmark.FORCE_ERROR: 2.0},
        {"case": "c", "controller": "b", "status": "failed", benchmark.FORCE_ERROR: None},
        {"case": "c", "controller": "z", "status": "ok", benchmark.FORCE_ERROR: 0.5},
    ]
    assert benchmark.rank_cases(rows, lambda r: r["case"]) == {"c": {"z": 1, "a": 2, "b": 3}}


def test_cases_are_every_combination_of_the_variations():
    suite = benchmark.BenchmarkSuite(
        cases={"line": benchmark.Case("thesis_ch3", ["duration=2"])},
        variations={"mu": {"none": [], "some": ["wall.friction_coefficient=0.2"]}, "f": {"c": []}},
        controllers=["parallel"],
    )
    names = benchmark.case_names(suite)
    assert [n for n, _, _ in names] == ["line-none-c", "line-some-c"]
    assert names[1][2] == ["duration=2", "wall.friction_coefficient=0.2"]


def test_an_unknown_controller_is_named(tmp_path):
    suite = tmp_path / "suite.yaml"
    suite.write_text("cases: {line: {scenario: thesis_ch3}}\ncontrollers: [pid_magic]\n")
    with pytest.raises(benchmark.BenchmarkError, match="controllers: unknown pid_magic"):
        benchmark.load_suite(suite)


def test_the_shipped_controller_file_holds_every_tuning_entry():
    shipped = benchmark.load_controllers()
    assert list(shipped) == [t.name for t in tuning.tunables()]
    for tunable in tuning.tunables():
        assert shipped[tunable.name][: len(tunable.base)] == list(tunable.base)
        gains = shipped[tunable.name][len(tunable.base) :]
        assert [g.split("=")[0] for g in gains] == list(tunable.gains)


def test_the_tuning_draws_are_seeded_and_inside_the_box():
    parallel = next(t for t in tuning.tunables() if t.name == "parallel")
    first, again = tuning.candidates(parallel), tuning.candidates(parallel)
    assert first == again and len(first) == tuning.BUDGET
    defaults = ParallelControllerParameters()
    for path, value in first[0].items():  # the defaults are one of the candidates
        assert value == pytest.approx(getattr(defaults, path.removeprefix("controller.")))
    for point in first[1:]:
        for path, value in point.items():
            ratio = value / first[0][path]
            assert 1 / 10 <= ratio <= 10  # the built-ins' range, default/10 to 10·default
    assert len({json.dumps(p) for p in first}) == len(first)


def test_the_score_weighs_a_centimetre_and_a_second_off_the_wall_as_a_newton():
    ok = {
        "status": "ok",
        "force_error_rms [N]": 0.5,
        "tangential_error_rms [m]": 0.01,
        "time_off_wall [s]": 0.25,
    }
    assert tuning.score(ok) == pytest.approx(1.75)
    assert tuning.score({**ok, "status": "lost_contact"}) == math.inf
    # The old winner: settled after 7.7 s off the wall, small errors in its short window.
    bounced = {
        **ok,
        "force_error_rms [N]": 0.084,
        "tangential_error_rms [m]": 0.0,
        "time_off_wall [s]": 7.72,
    }
    assert tuning.score(bounced) > tuning.score(ok)


def test_the_written_controller_file_loads_back(tmp_path):
    chosen = {
        "parallel": ["controller=!ParallelControllerParameters {}", "controller.damping=3.5"]
    }
    path = tmp_path / "controllers.yaml"
    path.write_text(tuning.controller_file(chosen, {"parallel": 0.25}))
    assert benchmark.load_controllers(path) == chosen
    assert re.search(r"parallel:  # score 0\.2500", path.read_text())
