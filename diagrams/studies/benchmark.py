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
from contour_tracking.diagrams.metrics import (
    EFFORT_ROW,
    SETTLE_AFTER_BOUNCING,
    compute_metrics,
    metrics_row,
)
from contour_tracking.diagrams.outputs import (
    atomic_write,
    plain_name,
    write_run_folder,
)
from contour_tracking.diagrams.scenario import (
    Scenario,
    ScenarioError,
    known_scenarios,
    load_scenario,
)
from contour_tracking.diagrams.studies.ranking import (
    METRICS,
    SETTLED,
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
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD, HYBRID

CONTROLLER_FILE = Path(__file__).resolve().parent.parent / "controllers.yaml"
STEADY_LABEL = "steady_from [s]"
COLUMNS = (*SIMULATION_ROW, *(c.name for c in EFFORT_ROW), SETTLED)
MAX_SEEDS = 100


STEADY_FROM = 2.0  # s: a case's steady window, by default, from here to the end of the run


@dataclass
class Case:
    scenario: str = ""  # a scenario name or a YAML file
    overrides: list[str] = field(default_factory=list)
    steady_from: float = STEADY_FROM  # s: the steady window, [steady_from, end], every run's


@dataclass
class TuningSuites:
    train: str = ""  # the suite file `contour tune SUITE` tunes on (from SUITE's folder)
    test: str = ""  # the held-out suite file it reports on


@dataclass
class BenchmarkSuite:
    cases: dict[str, Case] = field(default_factory=dict)
    variations: dict[str, dict[str, list[str]]] = field(default_factory=dict)
    controllers: list[str] = field(default_factory=list)  # controller-file or registry names
    controller_file: str = ""  # default: diagrams/controllers.yaml
    plugins: list[str] = field(default_factory=list)  # modules or .py files (plugins.py)
    seeds: int = 1  # noise seeds of every case whose sensor has noise (sensor.seed = 1..N)
    ranking: dict[str, float] = field(default_factory=dict)  # metric → weight (default: all 1)
    titles: dict[str, str] = field(default_factory=dict)  # a case's or an option's name in words
    tuning: TuningSuites = field(default_factory=TuningSuites)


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
        if not (math.isfinite(case.steady_from) and case.steady_from > 0.0):
            raise BenchmarkError(
                f"{path}: cases.{name}.steady_from: {case.steady_from!r} s; allowed: a "
                "positive time before the end of the run"
            )
    if not 1 <= suite.seeds <= MAX_SEEDS:
        raise BenchmarkError(f"{path}: seeds: {suite.seeds}; allowed: 1 to {MAX_SEEDS}")
    unknown_metrics = [m for m in suite.ranking if m not in METRICS]
    if unknown_metrics:
        raise BenchmarkError(
            f"{path}: ranking: unknown {', '.join(unknown_metrics)}; allowed: {', '.join(METRICS)}"
        )
    weights = list(suite.ranking.values())
    if any(not (math.isfinite(w) and w >= 0.0) for w in weights) or (weights and not sum(weights)):
        raise BenchmarkError(
            f"{path}: ranking: weights {weights}; allowed: finite, ≥ 0, not all 0"
        )
    for role in ("train", "test"):
        named = getattr(suite.tuning, role)
        if named and not (path.parent / named).is_file():
            raise BenchmarkError(f"{path}: tuning.{role}: no file {path.parent / named}")
    options = [len(o) for o in suite.variations.values()]
    counted = " × ".join(
        [
            f"{len(suite.cases)} cases",
            *map(str, options),
            f"{len(suite.controllers)} controllers",
            f"{suite.seeds} seeds",
        ]
    )
    runs = len(suite.cases) * math.prod(options) * len(suite.controllers) * suite.seeds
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
    default gains, and the hybrid controller (Table 3.2.2's gains) with each registered
    feedforward as hybrid_<feedforward> at that one's defaults: the feedforward axis. A
    controller file's entry of the same name (tuned gains) wins."""
    return {
        **{choice.name: list(choice_overrides(choice)) for choice in CONTROLLERS},
        **{
            f"hybrid_{choice.name}": [
                f"controller=!{HYBRID.tag} {{}}",
                f"feedforward=!{choice.tag} {{}}",
            ]
            for choice in FEEDFORWARD
        },
    }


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


def seeds_of(name: str, case: Case, overrides: list[str], seeds: int, source="") -> list:
    """The noise seeds a case (`name` of the suite file `source`, with a variation's
    `overrides`) runs: 1..seeds if its sensor has noise, else [None] (one run, the
    scenario's own seed). A case that does not load runs once and fails with its
    message; a steady window that starts at or after the run's end is refused."""
    try:
        scenario = load_scenario(case.scenario, overrides)
    except ScenarioError:
        return [None]
    if case.steady_from >= scenario.duration:
        raise BenchmarkError(
            f"{source}: cases.{name}.steady_from: {case.steady_from:g} s; allowed: above 0 "
            f"and below the run's duration, {scenario.duration:g} s"
        )
    return list(range(1, seeds + 1)) if scenario.sensor.noise_std > 0.0 else [None]


def run_folder(out: Path, label: str, controller: str, seed: int | None) -> Path:
    """runs/<case>/<controller>, or runs/<case>/seed<k>/<controller> for a noisy case."""
    return out / "runs" / label / ("" if seed is None else f"seed{seed}") / controller


def plan_runs(
    suite: BenchmarkSuite, controllers: dict[str, list[str]], out: Path, source=""
) -> list:
    """One job per case × controller × seed; its labels name the case's window too, so a
    rerun after the window changed runs again."""
    jobs = []
    for label, options, overrides in case_names(suite):
        case = suite.cases[options["case"]]
        for seed in seeds_of(options["case"], case, overrides, suite.seeds, source):
            noise = [] if seed is None else [f"sensor.seed={seed}"]
            for controller, chosen in controllers.items():
                folder = run_folder(out, label, controller, seed)
                specs = (case.scenario, [*chosen, *overrides, *noise])
                labels = {
                    **options,
                    "controller": controller,
                    "seed": "" if seed is None else seed,
                    STEADY_LABEL: case.steady_from,
                }
                jobs.append(job(labels, specs, args=(str(folder), case.steady_from)))
    return jobs


def settled_at(logs: dict, start: float) -> bool:
    """Whether a run has settled when its steady window [start, end] opens: the log
    reaches the window, the tool touches the wall (F_N > 0) at every sample of it, and
    it landed for the last time at least SETTLE_AFTER_BOUNCING before it (the impact's
    ringing decayed, as the run's own statistics window waits)."""
    t, touching = logs["t"], logs["F_N"] > 0.0
    window = t >= start
    if not window.any() or not touching[window].all():
        return False
    off = np.flatnonzero(~touching & ~window)
    landing = t[off[-1] + 1] if off.size else t[0]
    return bool(landing <= start - SETTLE_AFTER_BOUNCING + 1e-9)


def judged_on_window(result, steady_from: float) -> dict:
    """A run's row on its case's common window: the transient metrics (impact peak,
    lift-offs, settling) from first contact, the errors and effort over [steady_from,
    end], and whether it had settled by steady_from (SETTLED)."""
    diverged = result.diverged is not None
    metrics = compute_metrics(
        result.logs,
        window_start=steady_from,
        diverged=diverged,
        torque_limits=result.torque_limits,
    )
    return {
        **result_row(result, metrics),
        **metrics_row(metrics, EFFORT_ROW),
        SETTLED: settled_at(result.logs, steady_from),
    }


def judge_case(scenario, steady_from: float = STEADY_FROM) -> dict:
    """One run's row on its case's window, no folder (the tuning's worker)."""
    from contour_tracking.diagrams.build import simulate

    return judged_on_window(simulate(scenario), steady_from)


def run_case(scenario, folder: str, steady_from: float = STEADY_FROM) -> dict:
    """One controller on one case, in its worker: simulate, write the folder whole (its
    metrics.json on the run's own window, as `contour run` writes it), the row on the
    case's window."""
    from contour_tracking.diagrams.build import simulate

    result = simulate(scenario)
    write_run_folder(result, scenario, Path(folder))
    return judged_on_window(result, steady_from)


def run_benchmark(suite_path, out_dir, **options) -> list[dict]:
    """Runs what OUT/results.csv lacks, then the leaderboard (markdown and HTML) and the
    figures; `options` go to runner.run_jobs (workers, scheduler, retry_failed,
    progress)."""
    from contour_tracking.diagrams.studies import leaderboard

    suite, controllers = load_suite(suite_path)
    out = Path(out_dir).resolve()  # a Dask worker's folder is not ours: paths are whole
    outcome = run_jobs(
        plan_runs(suite, controllers, out, str(suite_path)),
        out,
        worker=run_case,
        columns=COLUMNS,
        **options,
    )
    rows = outcome.rows
    names = [out / name for name in leaderboard.output_names(suite)]
    runs = f"the runs' folders in {out / 'runs'}"
    with after_the_runs(outcome.path, len(rows), names, [runs]) as kept:
        board = leaderboard.Board(
            rows, suite, list(controllers), str(suite_path), case_names(suite), run_folder
        )
        for path, write in board.outputs(out).items():
            kept.done(atomic_write(path, write))
    return rows


def main(suite_path: str, out_dir: str | None = None, **options) -> int:
    out = Path(out_dir or Path("out") / "benchmark" / Path(suite_path).stem)
    rows = run_benchmark(suite_path, out, **options)
    print(f"{len(rows)} runs; wrote {out}/leaderboard.md, leaderboard.html and the figures")
    return 0
