"""The benchmark (diagrams/studies/benchmark.py) end to end on a two-case, two-controller
suite, and the tuning procedure's pieces (diagrams/studies/tuning.py)."""

import json
import math
import re

import numpy as np
import pytest

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.studies import benchmark, leaderboard, ranking, tuning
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


def test_every_controller_is_judged_on_the_same_samples_of_its_case(ran):
    # hybrid_constant and parallel bounce differently after first contact; their steady
    # metrics cover the same samples, the case's window [steady_from, end].
    _, out, rows = ran
    assert len(rows) == 4 and all(r["status"] == "ok" and r[ranking.SETTLED] for r in rows)
    for case in ("line", "disc"):
        mine = {r["controller"]: r for r in rows if r["case"] == case}
        assert mine["hybrid_constant"]["bouncing_end [s]"] != mine["parallel"]["bouncing_end [s]"]
        for controller, row in mine.items():
            assert row["window_start [s]"] == benchmark.STEADY_FROM
            logs = read_log(out / "runs" / case / controller / "log.npz")
            window = logs["t"] >= benchmark.STEADY_FROM
            by_hand = np.sqrt(np.mean((logs["F_ref"] - logs["F_N"])[window] ** 2))
            assert row[ranking.FORCE_ERROR] == pytest.approx(by_hand, rel=1e-12)
            own = json.loads((out / "runs" / case / controller / "metrics.json").read_text())
            assert own["window"][0] < benchmark.STEADY_FROM  # its own window: not the case's


def test_a_run_not_settled_when_the_window_opens_fails_its_steady_metrics():
    t = np.arange(0.0, 3.0, 0.002)
    force = np.where(t > 0.3, 10.0, 0.0)
    bouncing = force * (np.sin(2 * np.pi * 5 * t) > -0.5)  # off the wall 1/6 of the time
    late = np.where(t < 1.95, bouncing, force)  # lands for good 0.05 s before the window
    assert benchmark.settled_at({"t": t, "F_N": force}, 2.0)
    assert not benchmark.settled_at({"t": t, "F_N": bouncing}, 2.0)
    assert not benchmark.settled_at({"t": t, "F_N": late}, 2.0)
    assert benchmark.settled_at({"t": t, "F_N": late}, 2.2)
    row = {"status": "ok", ranking.SETTLED: False, ranking.FORCE_ERROR: 0.1, "lift_offs": 9}
    assert ranking.metric_value(row, ranking.METRICS["force_rms"]) is None
    assert ranking.metric_value(row, ranking.METRICS["lift_offs"]) == 9


def test_the_leaderboard_shows_the_rule_the_ranks_and_the_figures(ran):
    _, out, rows = ran
    text = (out / "leaderboard.md").read_text()
    assert "weighted mean of its metric ranks" in text and "Pareto set:" in text
    for row in rows:
        shown = f"{row[ranking.FORCE_ERROR]:.3g} ("
        assert shown in text, shown
    for name in leaderboard.output_names(benchmark.load_suite(ran[0])[0]):
        assert (out / name).stat().st_size > 1000, name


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
    suite = benchmark.BenchmarkSuite(cases={"c": benchmark.Case("thesis_ch3")})
    good = {"status": "ok", ranking.SETTLED: True, "lift_offs": 2, "impact_peak [N]": 100.0}
    rows = [
        {**good, "case": "c", "controller": "a", ranking.FORCE_ERROR: 2.0},
        {"case": "c", "controller": "b", "status": "failed", "message": "needs the contour"},
        {**good, "case": "c", "controller": "z", ranking.FORCE_ERROR: 0.5},
    ]
    board = leaderboard.Board(
        rows,
        suite,
        ["a", "b", "z"],
        "suite.yaml",
        benchmark.case_names(suite),
        benchmark.run_folder,
    )
    (case,) = board.cases
    assert case.ranks["force_rms"] == {"z": (1, False), "a": (2, False), "b": (3, False)}
    assert [c for c, *_ in board.overall()][-1] == "b"
    assert "b did not run: needs the contour" in board.markdown({})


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


def test_each_registered_feedforward_enters_on_the_hybrid_controller():
    from contour_tracking.diagrams.scenario import load_scenario
    from contour_tracking.systems.choices import FEEDFORWARD

    known = benchmark.known_controllers()
    for choice in FEEDFORWARD:
        scenario = load_scenario("circle_convex", known[f"hybrid_{choice.name}"])
        assert isinstance(scenario.feedforward, choice.parameters), choice.name
        assert type(scenario.controller).__name__ == "HybridControllerParameters"
    # The controller file's entry of the same name wins: the thesis's constant gains.
    assert known["hybrid_constant"] == benchmark.load_controllers()["hybrid_constant"]


def test_the_shipped_controller_file_holds_every_tuning_entry():
    shipped = benchmark.load_controllers()
    assert list(shipped) == [t.name for t in tuning.tunables()]
    for tunable in tuning.tunables():
        assert shipped[tunable.name][: len(tunable.base)] == list(tunable.base)
        gains = shipped[tunable.name][len(tunable.base) :]
        assert [g.split("=")[0] for g in gains] == list(tunable.gains)


def test_the_search_is_seeded_starts_at_the_defaults_and_stays_in_the_box():
    parallel = next(t for t in tuning.tunables() if t.name == "parallel")
    target = {p: low * (high / low) ** 0.8 for p, (low, high) in parallel.gains.items()}

    def evaluate(batch, runs, split):  # a bowl in log space about `target`, no runs
        seen.extend(point for _, _, point in batch)
        return [sum(math.log(v / target[p]) ** 2 for p, v in pt.items()) for _, _, pt in batch]

    seen = []
    best = tuning.search([parallel], [], 24, evaluate)
    first, seen = seen, []
    assert tuning.search([parallel], [], 24, evaluate) == best and seen == first
    assert len(first) == 24 and len({json.dumps(p) for p in first}) == 24
    defaults = ParallelControllerParameters()
    for path, value in first[0].items():  # the first trial: the registry's defaults
        assert value == pytest.approx(getattr(defaults, path.removeprefix("controller.")))
    for point in first:
        for path, value in point.items():
            low, high = parallel.gains[path]
            assert low <= value <= high
    start = evaluate([(parallel, "0", first[0])], [], "train")[0]
    assert best["parallel"][0] < 0.5 * start  # the sampler moves towards the target


def test_tuning_reports_train_and_held_out_ranks(tmp_path):
    (tmp_path / "train.yaml").write_text(
        "cases: {line: {scenario: thesis_ch3, overrides: [duration=1.6], steady_from: 1.2}}\n"
        "controllers: [parallel]\n"
    )
    (tmp_path / "test.yaml").write_text(
        "cases: {disc: {scenario: circle_convex, overrides: [duration=1.6], steady_from: 1.2}}\n"
        "controllers: [parallel]\n"
    )
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "cases: {line: {scenario: thesis_ch3}}\ncontrollers: [parallel]\n"
        "tuning: {train: train.yaml, test: test.yaml}\n"
    )
    out = tmp_path / "out"
    chosen, train, test = tuning.tune(
        out, 1, controller_path=out / "c.yaml", suite=suite, workers=2, progress=False
    )
    names = [t.name for t in tuning.tunables()]
    assert list(chosen) == list(train) == list(test) == names
    assert benchmark.load_controllers(out / "c.yaml") == chosen
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 1 + 2 * len(names)  # budget 1: each one trial, then its test run
    assert sum(",test," in r for r in rows) == len(names)
    table = (out / tuning.GENERALISATION).read_text()
    assert "| controller | train score | train rank | test score | test rank |" in table
    for name in names:
        assert re.search(rf"\| {name} \| [^|]+ \| \d+ \| [^|]+ \| \d+ \|", table), name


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
    path.write_text(tuning.controller_file(chosen, {"parallel": 0.25}, "the thesis line"))
    assert benchmark.load_controllers(path) == chosen
    assert re.search(r"parallel:  # score 0\.2500", path.read_text())


@pytest.mark.parametrize(
    ("text", "refusal"),
    [
        ("seeds: 0\n", "seeds: 0; allowed: 1 to 100"),
        ("ranking: {force: 1}\n", "ranking: unknown force; allowed: force_rms, e_s_rms"),
        ("ranking: {force_rms: -1}\n", "ranking: weights [-1.0]; allowed: finite, ≥ 0"),
        ("tuning: {train: nowhere.yaml}\n", "tuning.train: no file"),
        ("cases: {line: {scenario: thesis_ch3, steady_from: 0}}\n", "cases.line.steady_from: 0"),
        (
            "cases: {line: {scenario: thesis_ch3, overrides: [duration=1], steady_from: 1.5}}\n",
            "cases.line.steady_from: 1.5 s; allowed: above 0 and below the run's duration, 1 s",
        ),
    ],
)
def test_a_bad_window_seed_count_rule_or_split_is_named(tmp_path, text, refusal):
    suite = tmp_path / "suite.yaml"
    base = "" if text.startswith("cases") else "cases: {line: {scenario: thesis_ch3}}\n"
    suite.write_text(base + text + "controllers: [parallel]\n")
    with pytest.raises(benchmark.BenchmarkError) as refused:
        loaded, controllers = benchmark.load_suite(suite)
        benchmark.plan_runs(loaded, controllers, tmp_path, str(suite))
    assert str(refused.value).startswith(f"{suite}: ") and refusal in str(refused.value)
