"""Studies count their runs before listing them, check their cases before running, and
`contour tune` writes its gains into --out, never into the package (issue 23)."""

from pathlib import Path
from types import SimpleNamespace

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.studies import benchmark, tuning
from contour_tracking.diagrams.studies.benchmark import CONTROLLER_FILE
from contour_tracking.diagrams.studies.results_table import RESULTS


def _never(*args, **kwargs):
    raise AssertionError("listed or ran before the count was checked")


def test_a_huge_suite_is_refused_before_its_cases_are_listed(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(benchmark, "case_names", _never)
    axes = "".join(f"  v{i}: {{{', '.join(f'o{j}: []' for j in range(40))}}}\n" for i in range(6))
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "cases: {line: {scenario: thesis_ch3}}\ncontrollers: [hybrid_fuzzy]\n"
        f"variations:\n{axes}"
    )
    assert main(["benchmark", str(suite), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err == (
        f"error: {suite}: 4096000000 runs (1 cases × 40 × 40 × 40 × 40 × 40 × 40 × 1 "
        "controllers × 1 seeds); a study holds at most 100000\n"
    )


def test_a_huge_tuning_budget_is_refused_before_its_candidates_are_drawn(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(tuning, "search", _never)
    argv = ["tune", "--budget", "1000000000", "--out", str(tmp_path / "out")]
    assert main(argv) == EXIT_BAD_INPUT
    tuned = sum(1 for t in tuning.tunables() if t.gains)  # the controllers and feedforwards
    assert f"--budget = 1000000000: {tuned * 10**9} runs" in capsys.readouterr().err


def test_a_suite_with_a_misspelt_override_fails_naming_the_file_and_case(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(benchmark, "run_jobs", _never)
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "cases:\n  line: {scenario: thesis_ch3}\n"
        "  disc: {scenario: circle_convex, overrides: ['wall.k_wal=3']}\n"
        "controllers: [hybrid_fuzzy]\n"
    )
    assert main(["benchmark", str(suite), "--out", str(tmp_path / "out")]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err
    assert err.startswith(f"error: {suite}: cases.disc: override 'wall.k_wal=3'")
    assert not (tmp_path / "out").exists()


def test_an_option_no_case_refuses_by_design_is_kept(tmp_path):
    # An estimated frame is refused for impedance on every case: the combination stays
    # a failed row of the default suite, not an error of the suite.
    suite, controllers = benchmark.load_suite(Path("benchmarks/suites/default.yaml"))
    assert "impedance" in controllers and "disc_estimated" in suite.cases


def test_tune_writes_its_gains_into_out_and_never_into_the_package(tmp_path, monkeypatch, capsys):
    before = CONTROLLER_FILE.read_bytes()

    def outcome(jobs, out_dir, **options):
        return SimpleNamespace(rows=[{"status": "ok"}] * len(jobs), path=out_dir / RESULTS)

    monkeypatch.setattr(tuning, "run_jobs", outcome)
    monkeypatch.setattr(tuning, "score", lambda row: 1.0)
    out = tmp_path / "out"
    assert main(["tune", "--budget", "1", "--out", str(out)]) == 0
    assert CONTROLLER_FILE.read_bytes() == before
    tuned = out / "controllers.yaml"
    assert benchmark.load_controllers(tuned).keys() == benchmark.load_controllers().keys()
    assert f"to ship these gains: cp {tuned} {CONTROLLER_FILE}" in capsys.readouterr().out
