"""`contour benchmark SUITE`: every controller on every case, one leaderboard.

A suite file (e.g. `benchmarks/suites/default.yaml`) names its cases and the
controllers to run on each:

    cases:                         # a base case: a scenario (one contour) and overrides
      line: {scenario: thesis_ch3}
      disc: {scenario: circle_convex}
    variations:                    # every case runs with every combination of these
      friction: {calibrated: [], none: ["friction=!NoFriction {}"]}
      force: {constant: [], sine: ["references.force_profile=!ForceSine {amplitude: 2}"]}
    controllers: [hybrid_fuzzy, impedance]   # names in the controller file

The controllers are named override lists in `diagrams/controllers.yaml` (their gains,
chosen by `contour tune`, diagrams/studies/tuning.py). A run's overrides are the
controller's, then the case's, then each variation option's, so a case may set the
task frame or the sensor of whichever controller runs on it. A controller whose law
cannot run a case (e.g. one that needs the known contour, on an estimated frame) fails
that run with the controller's own message, and the leaderboard says so.

Every run is a runner Job (diagrams/studies/runner.py: progress, resume, --workers,
Dask); its worker writes the run's folder (log.npz, metrics.json, scenario.yaml) under
OUT/runs/, whole (outputs.write_run_folder), and returns its row: diagrams.metrics.ROW
and EFFORT_ROW. This module then writes OUT/leaderboard.md and one figure per case with
every controller overlaid.
"""

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contour_tracking.diagrams import plugins
from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.metrics import EFFORT_ROW, metrics_row
from contour_tracking.diagrams.outputs import (
    atomic_write,
    atomic_write_text,
    plain_name,
    write_run_folder,
)
from contour_tracking.diagrams.scenario import (
    Scenario,
    ScenarioError,
    known_scenarios,
    load_scenario,
)
from contour_tracking.diagrams.studies.runner import (
    SIMULATION_ROW,
    after_the_runs,
    check_run_count,
    job,
    result_row,
    run_jobs,
)
from contour_tracking.diagrams.typed_yaml import typed_from_file
from contour_tracking.systems.choices import CONTROLLERS

CONTROLLER_FILE = Path(__file__).resolve().parent.parent / "controllers.yaml"
COLUMNS = (*SIMULATION_ROW, *(c.name for c in EFFORT_ROW))
FORCE_ERROR = "force_error_rms [N]"
# The leaderboard's columns per run, as (row name, heading).
SHOWN = (
    ("status", "status"),
    (FORCE_ERROR, "F error RMS [N]"),
    ("impact_peak [N]", "impact peak [N]"),
    ("lift_offs", "lift-offs"),
    ("tangential_error_rms [m]", "e_s RMS [m]"),
    ("normal_angle_error_rms [deg]", "angle error RMS [°]"),
    ("torque_chattering [N·m]", "Γ_τ [N·m]"),
    ("torque_effort [N²·m²·s]", "Σ τ²Δt [N²·m²·s]"),
)


@dataclass
class Case:
    scenario: str = ""  # a scenario name or a YAML file
    overrides: list[str] = field(default_factory=list)


@dataclass
class BenchmarkSuite:
    cases: dict[str, Case] = field(default_factory=dict)
    variations: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    controllers: list[str] = field(default_factory=list)  # controller-file or registry names
    controller_file: str = ""  # default: diagrams/controllers.yaml
    plugins: list[str] = field(default_factory=list)  # modules or .py files (plugins.py)


class BenchmarkError(ScenarioError):
    """A suite that cannot run, with the file and the field in the message."""


@dataclass
class ControllerFile:
    controllers: dict[str, list[str]] = field(default_factory=dict)  # name → overrides


def load_controllers(path: str | Path = CONTROLLER_FILE) -> dict[str, list[str]]:
    """name → overrides, from a controller file."""
    return typed_from_file(path, ControllerFile).controllers


# The baselines the speed and accuracy targets cover besides the shipped scenarios: each
# on the thesis line and the convex disc, and the one that can, with an estimated frame.
NO_FEEDFORWARD = "feedforward=!NoFeedforward {}"
BASELINES = tuple(c.name for c in CONTROLLERS if not c.uses_feedforward)
BASELINE_SCENARIOS = ("thesis_ch3", "circle_convex")
ESTIMATED_BASELINE = ("parallel", "circle_convex_estimated")


def shipped_cases() -> dict[str, Scenario]:
    """name → scenario: every shipped scenario, and each baseline controller of
    diagrams/controllers.yaml (its tuned gains) on BASELINE_SCENARIOS, plus
    ESTIMATED_BASELINE: the cases benchmarks/bench.py times and tests/test_accuracy.py
    holds to a tight run."""
    controllers = load_controllers()
    pairs = [(c, s) for s in BASELINE_SCENARIOS for c in BASELINES] + [ESTIMATED_BASELINE]
    return {
        **{name: load_scenario(name) for name in known_scenarios()},
        **{f"{s} + {c}": load_scenario(s, controllers[c]) for c, s in pairs},
    }


def load_suite(path: str | Path) -> tuple[BenchmarkSuite, dict[str, list[str]]]:
    """The suite and the overrides of each of its controllers, checked."""
    path = Path(path)
    suite = typed_from_file(path, BenchmarkSuite)
    # A suite's plug-ins, a relative file path read from the suite's folder.
    plugins.load([str(path.parent / p) if p.endswith(".py") else p for p in suite.plugins])
    if not suite.cases:
        raise BenchmarkError(f"{path}: cases: at least one case is needed")
    if not suite.controllers:
        raise BenchmarkError(f"{path}: controllers: at least one controller is needed")
    for name, options in suite.variations.items():
        if not options:
            raise BenchmarkError(f"{path}: variations.{name}: at least one option is needed")
    for name, case in suite.cases.items():
        if not case.scenario:
            raise BenchmarkError(f"{path}: cases.{name}.scenario: missing")
    options = [len(o) for o in suite.variations.values()]
    counted = " × ".join(
        [f"{len(suite.cases)} cases", *map(str, options), f"{len(suite.controllers)} controllers"]
    )
    runs = len(suite.cases) * math.prod(options) * len(suite.controllers)
    check_run_count(runs, str(path), counted)  # before case_names lists them
    check_names(suite, str(path))
    where = path.parent / suite.controller_file if suite.controller_file else CONTROLLER_FILE
    known = known_controllers(where)
    unknown = [c for c in suite.controllers if c not in known]
    if unknown:
        raise BenchmarkError(
            f"{path}: controllers: unknown {', '.join(unknown)}; {where} has "
            f"{', '.join(load_controllers(where))} and the registry "
            f"{', '.join(CONTROLLERS.names())}"
        )
    controllers = {name: known[name] for name in suite.controllers}
    check_scenarios(suite, controllers, str(path))
    return suite, controllers


def check_scenarios(suite: BenchmarkSuite, controllers: dict[str, list[str]], source: str):
    """Load each case with its overrides, then each variation's option and each
    controller on a case that takes it, so that a misspelt override or an unknown
    scenario fails now, naming the file and where in it, as an ablation's does. Only
    what no case takes is refused: a combination the rules refuse (an estimated frame
    for a baseline) stays a failed row."""

    def load(where, overrides_of):
        errors = []
        for name, case in suite.cases.items():
            try:
                return load_scenario(case.scenario, overrides_of(case))
            except ScenarioError as error:
                errors.append(f"{where} (on case {name}): {error}")
        raise BenchmarkError(f"{source}: {errors[0]}")

    for name, case in suite.cases.items():
        try:
            load_scenario(case.scenario, case.overrides)
        except ScenarioError as error:
            raise BenchmarkError(f"{source}: cases.{name}: {error}") from None
    for axis, options in suite.variations.items():
        for option, extra in options.items():
            load(f"variations.{axis}.{option}", lambda case, e=extra: [*case.overrides, *e])
    for controller, chosen in controllers.items():
        load(f"controllers.{controller}", lambda case, c=chosen: [*c, *case.overrides])


def choice_overrides(choice) -> tuple[str, ...]:
    """The overrides that choose a registered controller at its default gains: with the
    fuzzy tuner (the thesis's method) if it takes feedforward gains, else none."""
    feedforward = (
        "feedforward=!FuzzyTunerParameters {}" if choice.uses_feedforward else NO_FEEDFORWARD
    )
    return (f"controller=!{choice.tag} {{}}", feedforward)


def registered_controllers() -> dict[str, list[str]]:
    """Every registered controller (plug-ins included) by its registry name, at its
    default gains; a controller file's entry of the same name (tuned gains) wins."""
    return {choice.name: list(choice_overrides(choice)) for choice in CONTROLLERS}


def known_controllers(path: str | Path = CONTROLLER_FILE) -> dict[str, list[str]]:
    """name → overrides of every controller a suite (or a sweep) may name: the registry's
    at their default gains, then the controller file's (tuned gains; a name in both is
    the file's)."""
    return {**registered_controllers(), **load_controllers(path)}


def check_names(suite: BenchmarkSuite, source: str) -> None:
    """The names that become folders, runs/<case>-<option>-…/<controller>, and columns
    (the variations'): plain names (outputs.plain_name); of the folders' names, no two
    of a field the same but for case, and no two cases one folder (nor two that differ
    only in case: one on a case-insensitive filesystem)."""

    def check(names, where, seen=None):
        for name in names:
            plain_name(name, f"{source}: {where}", BenchmarkError, seen)

    check(suite.cases, "cases", {})
    check(suite.variations, "variations")  # columns, not folders
    for axis, options in suite.variations.items():
        check(options, f"variations.{axis}", {})
    check(suite.controllers, "controllers", {})
    seen: dict[str, tuple[str, dict]] = {}
    for label, options, _ in case_names(suite):
        first, given = seen.setdefault(label.casefold(), (label, options))
        if given is options:
            continue
        folders = (
            f"both the folder runs/{label}"
            if first == label
            else f"runs/{first} and runs/{label}, one folder on a case-insensitive filesystem"
        )
        raise BenchmarkError(
            f"{source}: cases, variations: {given} and {options} are {folders}; rename a "
            "case or an option"
        )


def case_names(suite: BenchmarkSuite) -> list[tuple[str, dict[str, str], list[str]]]:
    """(label, {axis: option}, overrides) of every case × combination of variations."""
    axes = list(suite.variations)
    combos = itertools.product(*(suite.variations[a].items() for a in axes))
    out = []
    for base, combo in itertools.product(suite.cases.items(), list(combos)):
        name, case = base
        options = {axis: option for axis, (option, _) in zip(axes, combo, strict=True)}
        overrides = [*case.overrides, *(o for _, extra in combo for o in extra)]
        out.append(("-".join([name, *options.values()]), {"case": name, **options}, overrides))
    return out


def plan_runs(suite: BenchmarkSuite, controllers: dict[str, list[str]], out: Path) -> list:
    jobs = []
    for label, options, overrides in case_names(suite):
        scenario = suite.cases[options["case"]].scenario
        for controller, chosen in controllers.items():
            folder = out / "runs" / label / controller
            specs = (scenario, [*chosen, *overrides])
            jobs.append(job({**options, "controller": controller}, specs, args=(str(folder),)))
    return jobs


def run_case(scenario, folder: str) -> dict:
    """One controller on one case, in its worker: simulate, write the folder whole, the
    row."""
    from contour_tracking.diagrams.build import simulate

    result = simulate(scenario)
    metrics = write_run_folder(result, scenario, Path(folder))
    return {**result_row(result, metrics), **metrics_row(metrics, EFFORT_ROW)}


# ---------------------------------------------------------------------------------------
# The leaderboard


def rank_cases(rows: list[dict], label_of) -> dict[str, dict[str, int]]:
    """case label → controller → rank (1 best): by RMS force error, a run that is not
    `ok` (or failed) after every run that is, those by their status then name."""
    by_case: dict[str, list[dict]] = {}
    for row in rows:
        by_case.setdefault(label_of(row), []).append(row)

    def key(row):
        ok = row["status"] == "ok" and row.get(FORCE_ERROR) is not None
        return (0, row[FORCE_ERROR], row["controller"]) if ok else (1, 0.0, row["controller"])

    return {
        case: {row["controller"]: i + 1 for i, row in enumerate(sorted(mine, key=key))}
        for case, mine in by_case.items()
    }


def _cell(value, digits: int = 4) -> str:
    if value is None or value == "":
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def leaderboard(rows: list[dict], suite: BenchmarkSuite, controllers: list[str], source="") -> str:
    axes = ["case", *suite.variations]

    def label_of(row):
        return "-".join(str(row[a]) for a in axes)

    ranks = rank_cases(rows, label_of)
    cases = list(dict.fromkeys(label_of(r) for r in rows))
    lines = [
        "# Contour-tracking benchmark",
        "",
        f"Generated by `contour benchmark {source}` (diagrams/studies/benchmark.py); the "
        "controllers' gains are diagrams/controllers.yaml's (`contour tune`, "
        "diagrams/studies/tuning.py). A case is named contour-variation-…; each run's "
        "folder is runs/<case>/<controller>/ in the output folder.",
        "",
        f"{len(controllers)} controllers × {len(cases)} cases. Ranking rule: in each case the "
        "controllers are ranked by the RMS normal-force error F_ref − F_N over the statistics "
        "window (from 0.2 s after the first-contact bouncing ends); a run that is not `ok` "
        "(lost contact, never touched, diverged, or failed: the law cannot run the case) "
        "ranks after every run that is. The overall rank is the mean of the case ranks; ties "
        "go to the lower median force error.",
        "",
        "## Overall",
        "",
        "| rank | controller | mean case rank | cases ok | median F error RMS [N] | "
        "median e_s RMS [m] | median Γ_τ [N·m] |",
        "|---|---|---|---|---|---|---|",
    ]
    summary = []
    for name in controllers:
        mine = [r for r in rows if r["controller"] == name]
        ok = [r for r in mine if r["status"] == "ok" and r.get(FORCE_ERROR) is not None]

        def median(column, runs=ok):
            values = [r[column] for r in runs if r.get(column) is not None]
            return float(np.median(values)) if values else None

        mean_rank = float(np.mean([ranks[label_of(r)][name] for r in mine]))
        typical = median(FORCE_ERROR)
        summary.append(
            (mean_rank, math.inf if typical is None else typical, name, ok, mine, median)
        )
    summary.sort(key=lambda s: (s[0], s[1]))
    for place, (mean_rank, _, name, ok, mine, median) in enumerate(summary, start=1):
        lines.append(
            f"| {place} | {name} | {mean_rank:.2f} | {len(ok)}/{len(mine)} | "
            f"{_cell(median(FORCE_ERROR))} | {_cell(median('tangential_error_rms [m]'))} | "
            f"{_cell(median('torque_chattering [N·m]'))} |"
        )
    lines += ["", "## Per case", ""]
    for case in cases:
        lines += [
            f"### {case}",
            "",
            f"![{case}: every controller's normal force and tangential error](fig_{case}.png)",
            "",
            "| rank | controller | " + " | ".join(h for _, h in SHOWN) + " |",
            "|---|---|" + "---|" * len(SHOWN),
        ]
        mine = sorted(
            (r for r in rows if label_of(r) == case), key=lambda r: ranks[case][r["controller"]]
        )
        for row in mine:
            cells = [_cell(row.get(column)) for column, _ in SHOWN]
            lines.append(
                f"| {ranks[case][row['controller']]} | {row['controller']} | "
                + " | ".join(cells)
                + " |"
            )
        failed = [r for r in mine if r["status"] == "failed"]
        for row in failed:
            lines.append(f"\n{row['controller']} did not run: {row.get('message', '')}")
        lines.append("")
    return "\n".join(lines)


def case_figure(logs_by_controller: dict[str, dict], title: str, path: Path) -> None:
    """F_N (top) and e_s (bottom) over time, every controller overlaid."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 6.4), dpi=80, layout="constrained")  # 48 of them in docs
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, sharex=True)
    for name, logs in logs_by_controller.items():
        top.plot(logs["t"], logs["F_N"], linewidth=1.0, label=name)
        bottom.plot(logs["t"], logs["e_s"], linewidth=1.0, label=name)
    reference = next(iter(logs_by_controller.values()), None)
    if reference is not None:
        top.plot(reference["t"], reference["F_ref"], "k--", linewidth=0.8, label="reference")
        settled = [g["F_N"][g["t"] >= 1.0] for g in logs_by_controller.values()]
        values = np.concatenate([s for s in settled if s.size] or [np.zeros(1)])
        low, high = np.percentile(values, [1, 99])
        pad = 0.2 * (high - low) + 0.5
        top.set_ylim(low - pad, high + pad)  # the impact spikes clipped
    top.set_ylabel("normal force F_N [N]")
    bottom.set_ylabel("tangential error e_s [m]")
    bottom.set_xlabel("time t [s]")
    for ax in (top, bottom):
        ax.grid(True, alpha=0.3)
    top.legend(fontsize=7, ncol=2)
    figure.suptitle(title, fontsize=11)
    figure.savefig(path)


def run_benchmark(suite_path, out_dir, **options) -> list[dict]:
    """Runs what OUT/results.csv lacks, then the leaderboard and the figures; `options`
    go to runner.run_jobs (workers, scheduler, retry_failed, progress)."""
    suite, controllers = load_suite(suite_path)
    out = Path(out_dir)
    outcome = run_jobs(
        plan_runs(suite, controllers, out), out, worker=run_case, columns=COLUMNS, **options
    )
    rows = outcome.rows
    labels = [label for label, _, _ in case_names(suite)]
    board, figures = out / "leaderboard.md", [out / f"fig_{label}.png" for label in labels]
    runs = f"the runs' folders in {out / 'runs'}"
    with after_the_runs(outcome.path, len(rows), [board, *figures], [runs]) as kept:
        text = leaderboard(rows, suite, list(controllers), source=str(suite_path))
        kept.done(atomic_write_text(board, text + "\n"))
        for label, figure in zip(labels, figures, strict=True):
            logs = {}
            for controller in controllers:
                folder = out / "runs" / label / controller
                if (folder / "log.npz").is_file():
                    logs[controller] = read_log(folder / "log.npz")
            kept.done(atomic_write(figure, lambda tmp, g=logs, t=label: case_figure(g, t, tmp)))
    return rows


def main(suite_path: str, out_dir: str | None = None, **options) -> int:
    out = Path(out_dir or Path("out") / "benchmark" / Path(suite_path).stem)
    rows = run_benchmark(suite_path, out, **options)
    print(f"{len(rows)} runs; wrote {out}/leaderboard.md and one figure per case")
    return 0
