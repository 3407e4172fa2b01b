"""Ctrl-C or SIGTERM outside the runner: while `contour reproduce` simulates or writes,
while a study writes its summary and figures from its complete table, while
`contour figures` redraws. Each says in one line exactly what is written and what is
not (outputs.KeptSoFar), and exits 130 (issue 16, class 2). Here the interrupt is a
KeyboardInterrupt raised where it would land; tests/test_signals.py sends real signals.
"""

from pathlib import Path
from types import SimpleNamespace

import pytest

from contour_tracking.diagrams import outputs
from contour_tracking.diagrams.build import SimulationInterrupted, simulate
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import (
    EXIT_INTERRUPTED,
    KeptInterrupt,
    KeptSoFar,
    RunFolder,
    verify_run_folder,
    write_run,
)
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import (
    ablation,
    benchmark,
    calibration,
    claim_robustness,
    derivative_study,
    figures,
    leaderboard,
    reproduce,
    tuning,
)
from contour_tracking.diagrams.studies import sweep as sw
from contour_tracking.diagrams.studies.results_table import RESULTS

ROOT = Path(__file__).resolve().parents[1]
FROM_THE_TABLE = "the same command writes the rest from the table, rerunning no run"
UNCHANGED = "not written (as it was before)"


def interrupted(*args, **kwargs):
    raise KeyboardInterrupt


def said(capsys) -> list[str]:
    """stderr's lines but the progress bar's ("[####....] 1/4 runs, ...")."""
    return [line for line in capsys.readouterr().err.splitlines() if not line.startswith("[")]


# ---------------------------------------------------------------------------------------
# KeptSoFar itself


def test_kept_so_far_names_what_is_written_and_what_is_not():
    kept = KeptSoFar(["out/a.md", "out/b.png"], written=["out/results.csv (all 3 rows)"])
    with pytest.raises(KeptInterrupt) as stopped, kept:
        kept.done(Path("out/a.md"))
        raise KeyboardInterrupt
    assert str(stopped.value) == (
        f"interrupted: written: out/results.csv (all 3 rows), out/a.md; {UNCHANGED}: out/b.png"
    )


def test_kept_so_far_leaves_other_errors_and_a_message_already_made_alone():
    with pytest.raises(KeptInterrupt, match="^the runner's own$"), KeptSoFar(["x"]):
        raise KeptInterrupt("the runner's own")
    with pytest.raises(ValueError), KeptSoFar(["x"]):
        raise ValueError("not an interrupt")


def test_a_long_list_is_cut_short_with_a_count():
    kept = KeptSoFar([f"fig_{i}.png" for i in range(10)])
    assert kept.message() == (
        f"interrupted: written: nothing; {UNCHANGED}: "
        + ", ".join(f"fig_{i}.png" for i in range(6))
        + " and 4 more"
    )


# ---------------------------------------------------------------------------------------
# A study stopped while it writes from its complete table


def test_a_sweep_stopped_while_drawing_keeps_its_table_and_the_rerun_only_draws(
    tmp_path, monkeypatch, capsys
):
    plan = tmp_path / "plan.yaml"
    plan.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01, 0.02]}\n")
    out = tmp_path / "out"
    argv = ["sweep", str(plan), "--out", str(out), "--workers", "1"]
    with monkeypatch.context() as patched:
        patched.setattr(sw, "plot_figure", interrupted)
        assert main(argv) == EXIT_INTERRUPTED
    assert said(capsys) == [
        f"interrupted: written: {out / RESULTS} (all 2 rows); {UNCHANGED}: "
        f"{out / sw.FIGURE}; {FROM_THE_TABLE}"
    ]
    assert not (out / sw.FIGURE).exists()
    assert main(argv) == 0  # what the line says: the figure, and no run
    assert "2 already in results.csv, not rerun" in capsys.readouterr().out
    assert (out / sw.FIGURE).is_file()


def test_an_ablation_stopped_while_plotting_says_which_files_it_wrote(
    tmp_path, monkeypatch, capsys
):
    plan = tmp_path / "plan.yaml"
    plan.write_text("scenario: thesis_ch3\nvariants: {a: ['duration=0.3'], b: ['duration=0.4']}\n")
    out = tmp_path / "out"
    monkeypatch.setattr(ablation, "_overlay", interrupted)
    assert main(["ablate", str(plan), "--out", str(out), "--workers", "1"]) == EXIT_INTERRUPTED
    assert said(capsys) == [
        f"interrupted: written: {out / RESULTS} (all 2 rows), the 2 variants' folders in "
        f"{out}, {out / 'comparison.md'}, {out / 'comparison.csv'}; {UNCHANGED}: "
        f"{out / 'force_error.png'}, {out / 'tangential_error.png'}; {FROM_THE_TABLE}"
    ]
    assert (out / "comparison.csv").is_file() and not (out / "force_error.png").exists()
    assert verify_run_folder(out / "a") == [] and verify_run_folder(out / "b") == []


def fake_outcome(jobs, out_dir, **options):
    """run_jobs as if every job's row were in OUT/results.csv."""
    return SimpleNamespace(rows=[{"status": "ok"}] * len(jobs), path=Path(out_dir) / RESULTS)


SUITE = "cases: {line: {scenario: thesis_ch3}}\ncontrollers: [hybrid_constant]\n"


def study(command, tmp_path, monkeypatch):
    """(argv, its table, the table's rows, what it writes from the table) for a study
    whose table is complete (its runs faked) and whose first step after the table is
    interrupted."""
    out = tmp_path / "out"
    if command == "study-derivative":
        monkeypatch.setattr(derivative_study, "run_study", lambda *a, **k: [{}] * 3)
        monkeypatch.setattr(derivative_study, "stable_band", interrupted)
        table = out / "derivative_study" / RESULTS
        written = [out / "derivative_study.md", out / "derivative_study.png"]
        return [command, "--out", str(out)], table, 3, written
    if command == "calibrate":
        monkeypatch.setattr(calibration, "run_study", lambda *a, **k: [{}] * 3)
        monkeypatch.setattr(calibration, "choose_admissible", interrupted)
        table = out / "calibration" / RESULTS
        written = [out / f"calibration.{ext}" for ext in ("md", "json", "png")]
        return [command, "--out", str(out)], table, 3, written
    if command == "study-claims":
        from contour_tracking.diagrams import build

        monkeypatch.setattr(claim_robustness, "run_study", lambda *a, **k: [{}] * 3)
        monkeypatch.setattr(build, "simulate", interrupted)  # the claims' wording
        table = out / "claim_robustness" / RESULTS
        written = [out / "claim_robustness.md", out / "claim_robustness.json"]
        calibration_file = str(ROOT / "docs" / "calibration.json")
        return [command, "--out", str(out), "--calibration", calibration_file], table, 3, written
    if command == "benchmark":
        suite = tmp_path / "suite.yaml"
        suite.write_text(SUITE)
        monkeypatch.setattr(benchmark, "run_jobs", fake_outcome)
        monkeypatch.setattr(leaderboard, "Board", interrupted)
        names = ["fig_pareto.png", "fig_line_force.png", "fig_line_e_s.png"]
        written = [out / name for name in [*names, "leaderboard.md", "leaderboard.html"]]
        return [command, str(suite), "--out", str(out)], out / RESULTS, 1, written
    assert command == "tune"
    monkeypatch.setattr(tuning, "run_jobs", fake_outcome)
    monkeypatch.setattr(tuning, "controller_file", interrupted)
    runs = sum(2 if t.gains else 1 for t in tuning.tunables())  # budget 2, or the base once
    written = [out / tuning.CONTROLLER_FILE.name, out / tuning.GENERALISATION]
    return [command, "--budget", "2", "--out", str(out)], out / RESULTS, runs, written


@pytest.mark.parametrize(
    "command", ["study-derivative", "calibrate", "study-claims", "benchmark", "tune"]
)
def test_a_study_stopped_after_its_table_says_the_table_is_kept(
    tmp_path, monkeypatch, capsys, command
):
    def never(*args):  # the shipped diagrams/controllers.yaml is never rewritten here
        raise AssertionError(f"wrote {args[0]}")

    monkeypatch.setattr(tuning, "atomic_write_text", never)
    argv, table, rows, not_written = study(command, tmp_path, monkeypatch)
    assert main(argv) == EXIT_INTERRUPTED
    written = [f"{table} (all {rows} rows)"]
    if command == "benchmark":
        written.append(f"the runs' folders in {tmp_path / 'out' / 'runs'}")
    assert said(capsys) == [
        f"interrupted: written: {', '.join(written)}; "
        f"{UNCHANGED}: {', '.join(map(str, not_written))}; {FROM_THE_TABLE}"
    ]
    assert not any(Path(p).exists() for p in not_written if Path(p).is_relative_to(tmp_path))


def test_an_interrupted_catalogue_writes_no_half_table(tmp_path):
    from contour_tracking.diagrams import catalogue

    calls = []

    def stopped_on_the_third(argv):  # what the CLI's main returns on Ctrl-C
        calls.append(argv)
        return EXIT_INTERRUPTED if len(calls) == 3 else main(argv)

    with pytest.raises(KeptInterrupt) as stopped:
        catalogue.main(stopped_on_the_third, str(tmp_path))
    assert len(calls) == 3, "the catalogue went on past the interrupt"
    assert str(stopped.value) == (
        f"interrupted: written: nothing; {UNCHANGED}: {tmp_path / 'bad_inputs.md'}"
    )
    assert list(tmp_path.iterdir()) == []


# ---------------------------------------------------------------------------------------
# `contour reproduce` stopped in each of its phases


@pytest.fixture(scope="module")
def results():
    """The reproduction's three runs, simulated once for the tests below."""
    return [simulate(load_scenario(name, ov)) for _, name, ov in reproduce.RUNS]


def outputs_of(out: Path) -> list[Path]:
    runs = [out / folder for folder, _, _ in reproduce.RUNS]
    return [*runs, out / "figures", out / "report.md", out / "claims.json"]


def previous_reproduction(out: Path) -> dict[str, bytes]:
    """A folder a previous reproduction left: its thesis_ch3/ and a figure; its files."""
    scenario = load_scenario("thesis_ch3", ["duration=0.2"])
    with RunFolder(out / "thesis_ch3") as staging:
        write_run(simulate(scenario), scenario, staging)
    (out / "figures").mkdir()
    (out / "figures" / "fig_3.2.1_path.png").write_bytes(b"the previous figure")
    return tree(out)


def tree(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


def reproduction_line(out: Path, written: int) -> str:
    """The line for a reproduction stopped after the first `written` of its outputs."""
    done, rest = outputs_of(out)[:written], outputs_of(out)[written:]
    shown = ", ".join(map(str, done)) or "nothing"
    return f"interrupted: written: {shown}; {UNCHANGED}: {', '.join(map(str, rest))}"


@pytest.mark.parametrize("how", [KeyboardInterrupt, "simulation"], ids=["pool", "in-process"])
def test_a_reproduction_stopped_while_simulating_writes_nothing_and_says_so(
    tmp_path, monkeypatch, capsys, how, results
):
    out = tmp_path / "r"
    out.mkdir()
    before = previous_reproduction(out)

    def stopped(*args, **kwargs):  # the pool's Ctrl-C, or simulate's in this process
        raise SimulationInterrupted(results[0]) if how == "simulation" else KeyboardInterrupt

    monkeypatch.setattr(reproduce, "simulate_scenarios", stopped)
    assert main(["reproduce", "--out", str(out)]) == EXIT_INTERRUPTED
    assert said(capsys) == [reproduction_line(out, 0)]
    assert tree(out) == before


@pytest.mark.parametrize(
    "phase, written",
    [("the second folder", 1), ("the figures", 3), ("the report", 4)],
)
def test_a_reproduction_stopped_while_writing_says_which_outputs_are_written(
    tmp_path, monkeypatch, capsys, results, phase, written
):
    out = tmp_path / "r"
    out.mkdir()
    before = previous_reproduction(out)
    monkeypatch.setattr(reproduce, "simulate_scenarios", lambda specs, workers: results)
    if phase == "the second folder":
        replays, write_replay = [], reproduce.write_replay

        def second_replay(*args):
            replays.append(args)
            if len(replays) == 2:
                raise KeyboardInterrupt
            return write_replay(*args)

        monkeypatch.setattr(reproduce, "write_replay", second_replay)
    elif phase == "the figures":
        monkeypatch.setattr(figures, "write_chapter4_figures", interrupted)
    else:
        monkeypatch.setattr(reproduce, "_window_table", interrupted)
    assert main(["reproduce", "--out", str(out)]) == EXIT_INTERRUPTED
    assert said(capsys) == [reproduction_line(out, written)]
    for folder in outputs_of(out)[:written]:  # what the line says is written: this run's
        assert folder.is_dir() and tree(folder) != {}
        if folder.name.startswith("thesis_"):
            assert verify_run_folder(folder) == []
            assert outputs.read_metrics(folder)["simulated_time"] == 10.0
    after = tree(out)
    if written < 3:  # the folders not written: the previous reproduction's, or none
        assert not (out / "thesis_ch4").exists()
    if written < 4:
        figures_before = {k: v for k, v in before.items() if k.startswith("figures/")}
        assert {k: v for k, v in after.items() if k.startswith("figures/")} == figures_before
    assert not (out / "report.md").exists()
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]  # no staging left


def test_redrawing_a_reproductions_figures_stopped_leaves_them_as_they_were(
    tmp_path, monkeypatch, capsys, results
):
    out = tmp_path / "r"
    monkeypatch.setattr(reproduce, "simulate_scenarios", lambda specs, workers: results)
    assert main(["reproduce", "--out", str(out)]) == 0
    before = tree(out / "figures")
    capsys.readouterr()
    monkeypatch.setattr(figures, "write_chapter4_figures", interrupted)  # after chapter 3's
    assert main(["figures", str(out), "--format", "svg"]) == EXIT_INTERRUPTED
    assert said(capsys) == [
        "stopped by Ctrl-C or SIGTERM: nothing was written, every output is as it was"
    ]
    assert tree(out / "figures") == before


def test_redrawing_an_older_folders_figures_stopped_says_each_is_whole(
    tmp_path, monkeypatch, capsys
):
    scenario = load_scenario("thesis_ch3", ["duration=0.3"])
    outputs.write_run_logs(simulate(scenario), scenario, tmp_path)  # no metrics.json
    monkeypatch.setattr(figures, "write_run_figures", interrupted)
    assert main(["figures", str(tmp_path)]) == EXIT_INTERRUPTED
    assert said(capsys) == [
        f"interrupted: the figures in {tmp_path} are each whole, redrawn or as they were; "
        "its log and scenario are untouched; the same command redraws them all"
    ]


def test_a_run_stopped_before_it_simulates_writes_nothing_and_says_so(
    tmp_path, monkeypatch, capsys
):
    from contour_tracking.diagrams import cli

    monkeypatch.setattr(cli, "build_diagram", interrupted)
    out = tmp_path / "run"
    assert main(["run", "thesis_ch3", "--out", str(out)]) == EXIT_INTERRUPTED
    assert said(capsys) == [
        "stopped by Ctrl-C or SIGTERM: nothing was written, every output is as it was"
    ]
    assert list(tmp_path.iterdir()) == []
