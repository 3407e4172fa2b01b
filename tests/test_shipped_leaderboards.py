"""The committed leaderboards (docs/benchmark/, docs/benchmark_feedforward/) are what
their suites' committed rows give under today's ranking code: a change of the rule, the
windows' bookkeeping or a suite's cases without a regeneration fails here."""

from pathlib import Path

import pytest

from contour_tracking.diagrams.studies import benchmark, leaderboard
from contour_tracking.diagrams.studies.results_table import RESULTS, decoded, read_results

ROOT = Path(__file__).resolve().parent.parent
SHIPPED = [("default", "benchmark"), ("feedforward", "benchmark_feedforward")]


@pytest.mark.parametrize(("suite_name", "folder"), SHIPPED)
def test_the_committed_leaderboard_is_what_its_rows_give(suite_name, folder, monkeypatch):
    monkeypatch.chdir(ROOT)  # the suite is named as it was run, relative to the checkout
    source = f"benchmarks/suites/{suite_name}.yaml"
    suite, controllers = benchmark.load_suite(source)
    jobs = benchmark.plan_runs(suite, controllers, ROOT / "out", source)
    _, rows, dropped = read_results(ROOT / "docs" / folder / RESULTS)
    assert not dropped
    by_key = {row["run_id"]: row for row in rows}
    assert set(by_key) == {j.key for j in jobs}, "the table holds exactly the suite's runs"
    labels = [name for name, _ in jobs[0].labels]
    board = leaderboard.Board(
        [decoded(by_key[j.key], labels) for j in jobs],
        suite,
        list(controllers),
        source,
        benchmark.case_names(suite),
        benchmark.run_folder,
    )
    committed = (ROOT / "docs" / folder / "leaderboard.md").read_text(encoding="utf-8")
    assert board.markdown(board.captions()) + "\n" == committed
