"""`contour tune [SUITE]`: each benchmark controller's gains chosen by one procedure,
the same budget for every controller, on a training suite, and reported on a held-out
suite; written to OUT/controllers.yaml (never into the package: copying it over
diagrams/controllers.yaml is the step that ships them) and OUT/generalisation.md
(train and test ranks side by side).

SUITE, a benchmark suite file, names both in `tuning: {train: FILE, test: FILE}`; without
it the training is the thesis line (thesis_ch3) alone and nothing is held out. Every case
of a suite (× its variations × its noise seeds) is judged on its steady window, as the
benchmark judges it (benchmark.judged_on_window).

The procedure (one for all): each registered controller (systems/choices.py, user
plug-ins included) and each feedforward that declares gains (on the hybrid controller)
is searched over the gains its registry entry declares (the built-ins': [default/10,
10·default], log scale) by Optuna's TPE sampler (multivariate, constant liar, seeded by
the controller's name), BUDGET trials, the first the registry's defaults, asked in
batches of BATCH: each batch is one round of runner jobs (diagrams/studies/runner.py;
a rerun resumes it), so every controller's trials of a round run side by side. TPE was
chosen by a measured comparison at equal budget (benchmarks/optimiser_comparison.py,
README "Tuning"). A trial's score is the mean over the training runs of

    score = RMS(F_ref − F_N) [N] + 100 N/m · RMS(e_s) [m] + 1 N/s · time off the wall [s]

the RMS over the case's steady window (1 cm of tangential error weighs as 1 N of force
error), the time off the wall counted from first contact (a second away weighs as 1 N).
Without that term a gain set that bounced the tool off the wall for 7.7 s of its 10 s,
then settled, won on the errors of its short window alone. A run that is not `ok`, or
not settled when its window opens, scores infinity. The lowest mean wins; its gains are
written, and it runs once on every held-out run.
The thesis's hybrid controller keeps Table 3.2.2's gains in its own entries
(hybrid_fuzzy, hybrid_constant, hybrid_none; run once on each split) and appears
re-tuned, with the fuzzy tuner, under its registry name, hybrid.
"""

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.outputs import atomic_write_text
from contour_tracking.diagrams.studies.benchmark import (
    COLUMNS,
    CONTROLLER_FILE,
    NO_FEEDFORWARD,
    SETTLED,
    STEADY_FROM,
    BenchmarkError,
    case_names,
    choice_overrides,
    judge_case,
    load_suite,
    seeds_of,
)
from contour_tracking.diagrams.studies.runner import (
    after_the_runs,
    check_count,
    check_run_count,
    job,
    run_jobs,
)
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD, HYBRID

TUNING_CASE = "thesis_ch3"
BUDGET = 24  # trials per tunable controller, its defaults included
BATCH = 8  # trials of each controller asked at once: one round of runner jobs
GENERALISATION = "generalisation.md"
SEED = 0
TANGENTIAL_WEIGHT = 100.0  # N/m: the score's weight on RMS(e_s)
OFF_WALL_WEIGHT = 1.0  # N/s: the score's weight on the time off the wall after first contact


@dataclass(frozen=True)
class Tunable:
    name: str
    base: tuple[str, ...]  # the overrides that choose the controller
    gains: dict  # override path → (low, high) of its log-uniform range; {} keeps the base


# The thesis's own hybrid controller at Table 3.2.2's gains, one entry per feedforward.
THESIS_ENTRIES = (
    Tunable("hybrid_fuzzy", ("feedforward=!FuzzyTunerParameters {}",), {}),
    Tunable("hybrid_constant", ("feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}",), {}),
    Tunable("hybrid_none", (NO_FEEDFORWARD,), {}),
)


def tunables() -> tuple[Tunable, ...]:
    """The thesis's entries, then every registered controller (user plug-ins included)
    over the gains its registry entry declares, then the hybrid controller (Table
    3.2.2's gains) with each feedforward that declares gains of its own, over those
    (hybrid_<feedforward>: the fuzzy tuner's λ, its peers' rates and bandwidths), each
    in registration order."""
    controllers = tuple(
        Tunable(
            choice.name,
            choice_overrides(choice),
            {f"controller.{gain}": span for gain, span in choice.gains.items()},
        )
        for choice in CONTROLLERS
        if choice.gains
    )
    feedforwards = tuple(
        Tunable(
            f"hybrid_{choice.name}_tuned",
            (f"controller=!{HYBRID.tag} {{}}", f"feedforward=!{choice.tag} {{}}"),
            {f"feedforward.{gain}": span for gain, span in choice.gains.items()},
        )
        for choice in FEEDFORWARD
        if choice.gains
    )
    return THESIS_ENTRIES + controllers + feedforwards


def _overrides(tunable: Tunable, point: dict) -> list[str]:
    return [*tunable.base, *(f"{path}={value!r}" for path, value in point.items())]


def score(row: dict) -> float:
    """The procedure's score (module docstring); infinity for a run that is not ok or not
    settled when its window opens."""
    force, tangential = row.get("force_error_rms [N]"), row.get("tangential_error_rms [m]")
    off_wall = row.get("time_off_wall [s]")
    if (
        row.get("status") != "ok"
        or row.get(SETTLED) is False
        or None in (force, tangential, off_wall)
    ):
        return math.inf
    return force + TANGENTIAL_WEIGHT * tangential + OFF_WALL_WEIGHT * off_wall


@dataclass(frozen=True)
class Run:
    """One run of a split: a suite's case × variation × seed."""

    label: str
    scenario: str
    overrides: tuple[str, ...]
    steady_from: float


def split_runs(suite_path: Path | None) -> list[Run]:
    """Every run of a suite (its cases × variations × noise seeds), or the thesis line
    alone for None."""
    if suite_path is None:
        return [Run(TUNING_CASE, TUNING_CASE, (), STEADY_FROM)]
    suite, _ = load_suite(suite_path)
    runs = []
    for label, options, overrides in case_names(suite):
        case = suite.cases[options["case"]]
        for seed in seeds_of(options["case"], case, overrides, suite.seeds, str(suite_path)):
            noise = () if seed is None else (f"sensor.seed={seed}",)
            name = label if seed is None else f"{label}-seed{seed}"
            runs.append(Run(name, case.scenario, (*overrides, *noise), case.steady_from))
    return runs


def mean_score(rows: list[dict]) -> float:
    return float(np.mean([score(r) for r in rows]))


class Evaluations:
    """Scores points through the runner: each call is one round of jobs (every point on
    every run of its split), appended to the rounds before it so that run_jobs resumes
    them from OUT/results.csv."""

    def __init__(self, out: Path, options: dict):
        self.out, self.options, self.jobs = out, options, []

    def __call__(self, batch: list[tuple[Tunable, str, dict]], runs: list[Run], split: str):
        """batch: (tunable, sample name, point); returns each point's mean score."""
        new = [
            job(
                {"split": split, "controller": t.name, "sample": sample, "case": r.label},
                (r.scenario, [*_overrides(t, point), *r.overrides]),
                args=(r.steady_from,),
            )
            for t, sample, point in batch
            for r in runs
        ]
        self.jobs += new
        outcome = run_jobs(self.jobs, self.out, worker=judge_case, columns=COLUMNS, **self.options)
        self.outcome = outcome
        rows = outcome.rows[len(self.jobs) - len(new) :]
        return [mean_score(rows[i * len(runs) : (i + 1) * len(runs)]) for i in range(len(batch))]


def defaults(tunable: Tunable) -> dict:
    """The centre of every range: the registry's default gains."""
    return {path: math.sqrt(low * high) for path, (low, high) in tunable.gains.items()}


def sampler_seed(tunable: Tunable, seed: int = SEED) -> int:
    """A seed per controller, from its name: adding one does not move another's trials."""
    return int.from_bytes(hashlib.sha256(f"{seed}:{tunable.name}".encode()).digest()[:4], "big")


def new_study(tunable: Tunable, sampler=None):
    """An Optuna study of the tunable's gains (TPE unless `sampler`), its first trial the
    defaults."""
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    if sampler is None:
        sampler = optuna.samplers.TPESampler(
            seed=sampler_seed(tunable),
            multivariate=True,
            constant_liar=True,
            n_startup_trials=BATCH,
        )
    study = optuna.create_study(sampler=sampler)
    study.enqueue_trial(defaults(tunable))
    return study


def distributions(tunable: Tunable) -> dict:
    from optuna.distributions import FloatDistribution

    return {p: FloatDistribution(low, high, log=True) for p, (low, high) in tunable.gains.items()}


def search(tunables_, runs: list[Run], budget: int, evaluate, studies=None):
    """Every tunable's ask/tell search, BATCH trials a round for all of them at once;
    returns name → (best mean score, its point). A tunable without gains runs its base
    once. `studies` (name → Optuna study) replaces the default TPE ones."""
    studies = studies or {t.name: new_study(t) for t in tunables_ if t.gains}
    best: dict[str, tuple[float, dict]] = {}
    fixed = [(t, "0", {}) for t in tunables_ if not t.gains]
    if fixed:
        for (t, _, point), value in zip(fixed, evaluate(fixed, runs, "train"), strict=True):
            best[t.name] = (value, point)
    for done in range(0, budget, BATCH):
        asked = []
        for t in tunables_:
            if t.gains:
                space = distributions(t)
                for _ in range(min(BATCH, budget - done)):
                    trial = studies[t.name].ask(space)
                    asked.append((t, trial))
        batch = [(t, str(trial.number), dict(trial.params)) for t, trial in asked]
        for (t, trial), (_, _, point), value in zip(
            asked, batch, evaluate(batch, runs, "train"), strict=True
        ):
            studies[t.name].tell(trial, value)
            if t.name not in best or value < best[t.name][0]:
                best[t.name] = (value, point)
    return best


def controller_file(chosen: dict[str, list[str]], scores: dict[str, float], train: str) -> str:
    lines = [
        "# The benchmark's controllers: name → the overrides that choose it and its gains.",
        "# Written by `contour tune` (diagrams/studies/tuning.py); the thesis's entries keep",
        "# Table 3.2.2's gains, the others are the tuning's winners (Optuna TPE) on",
        f"# {train}, score = RMS force error + {TANGENTIAL_WEIGHT:g} N/m · RMS e_s",
        f"# + {OFF_WALL_WEIGHT:g} N/s · time off the wall after first contact.",
        "controllers:",
    ]
    for name, overrides in chosen.items():
        note = f"  # score {scores[name]:.4f}" if name in scores else ""
        lines.append(f"  {name}:{note}")
        lines += [f"    - {json.dumps(o)}" for o in overrides]  # a JSON string is YAML
    return "\n".join(lines) + "\n"


def check_budget(budget: int) -> None:
    """--budget at least 1, and its runs (budget × the tunable controllers) counted
    against runner.MAX_RUNS before any is listed."""
    check_count("--budget", budget)
    tuned = sum(1 for tunable in tunables() if tunable.gains)
    counted = f"{budget} × {tuned} tuned entries"
    check_run_count(budget * tuned, f"--budget = {budget}", counted)


def _ranks(scores: dict[str, float]) -> dict[str, int]:
    return {n: i for i, n in enumerate(sorted(scores, key=lambda n: (scores[n], n)), start=1)}


def generalisation(train: dict[str, float], test: dict[str, float], names: tuple[str, str]) -> str:
    """The tuned controllers' train and test scores and ranks side by side."""
    lines = [
        "# Tuning: train and held-out test",
        "",
        f"Trained on {names[0]}, tested on {names[1]} (`contour tune`, "
        "diagrams/studies/tuning.py): each controller's mean score over the split's runs "
        "(lower is better; inf: a run not ok or not settled).",
        "",
        "| controller | train score | train rank | test score | test rank |",
        "|---|---|---|---|---|",
    ]
    train_rank, test_rank = _ranks(train), _ranks(test) if test else {}
    for name in sorted(train, key=lambda n: (train_rank[n], n)):
        shown = (f"{test[name]:.4g}", str(test_rank[name])) if test else ("—", "—")
        lines.append(
            f"| {name} | {train[name]:.4g} | {train_rank[name]} | {shown[0]} | {shown[1]} |"
        )
    return "\n".join(lines) + "\n"


def tune(
    out_dir: Path,
    budget: int = BUDGET,
    controller_path: Path = CONTROLLER_FILE,
    suite: Path | None = None,
    **options,
):
    """Searches every tunable on the training runs, runs each winner on the held-out
    runs (resuming OUT/results.csv), writes the controller file and OUT/generalisation.md;
    returns (chosen overrides, train scores, test scores)."""
    check_budget(budget)
    if suite is None:
        train_runs, test_runs, names = split_runs(None), [], (TUNING_CASE, "nothing")
    else:
        named, _ = load_suite(suite)
        if not (named.tuning.train and named.tuning.test):
            raise BenchmarkError(f"{suite}: tuning: name a train and a test suite file")
        train_path, test_path = (
            Path(suite).parent / f for f in (named.tuning.train, named.tuning.test)
        )
        train_runs, test_runs = split_runs(train_path), split_runs(test_path)
        names = (str(train_path), str(test_path))
    evaluate = Evaluations(Path(out_dir), options)
    everyone = tunables()
    best = search(everyone, train_runs, budget, evaluate)
    chosen = {t.name: _overrides(t, best[t.name][1]) for t in everyone}
    train = {t.name: best[t.name][0] for t in everyone}
    test = {}
    if test_runs:
        batch = [(t, "best", best[t.name][1]) for t in everyone]
        test = dict(zip(train, evaluate(batch, test_runs, "test"), strict=True))
    report = Path(out_dir) / GENERALISATION
    outcome = evaluate.outcome
    with after_the_runs(outcome.path, len(outcome.rows), [controller_path, report]) as kept:
        scores = {t.name: train[t.name] for t in everyone if t.gains}
        text = controller_file(chosen, scores, names[0])
        kept.done(atomic_write_text(Path(controller_path), text))
        kept.done(atomic_write_text(report, generalisation(train, test, names)))
    return chosen, train, test


def main(out_dir: str | None = None, budget: int = BUDGET, suite: str | None = None, **options):
    """Tunes into OUT (never inside the installed package): OUT/controllers.yaml holds
    the winners, OUT/generalisation.md their train and test ranks; `cp
    OUT/controllers.yaml diagrams/controllers.yaml` in a checkout promotes them to the
    benchmark's default (README, "Tuning")."""
    out = Path(out_dir or "out/tuning")
    written = out / CONTROLLER_FILE.name
    _, train, test = tune(out, budget, controller_path=written, suite=suite, **options)
    for name, value in train.items():
        held = f", test {test[name]:.4f}" if name in test else ""
        print(f"{name}: train {value:.4f}{held}")
    print(
        f"wrote {written} and {out / GENERALISATION}; to ship these gains: cp {written} "
        f"{CONTROLLER_FILE}"
    )
    return 0
