"""`contour tune`: each benchmark controller's gains chosen by one procedure, the same
budget for every controller, written to OUT/controllers.yaml (never into the package:
copying that file over diagrams/controllers.yaml is the step that ships them).

The procedure (one for all): on the tuning case, the thesis line of thesis_ch3 (its
calibrated joint friction, start pose and 10 N / 5 cm references), each registered
controller (systems/choices.py, user plug-ins included) runs at its default gains and at
BUDGET − 1 points drawn log-uniformly from each gain's range in its registry entry (the
built-ins': [default/10, 10·default]), seed SEED. Its score is

    score = RMS(F_ref − F_N) [N] + 100 N/m · RMS(e_s) [m] + 1 N/s · time off the wall [s]

the RMS over the statistics window (1 cm of tangential error weighs as 1 N of force
error), the time off the wall counted from first contact (a second away weighs as 1 N).
Without that term a gain set that bounced the tool off the wall for 7.7 s of its 10 s,
then settled, won on the errors of its short window alone. A run that is not `ok`
scores infinity. The lowest score wins; its gains are written.
The thesis's hybrid controller keeps Table 3.2.2's gains in its own entries
(hybrid_fuzzy, hybrid_constant, hybrid_none) and appears re-tuned, with the fuzzy tuner,
under its registry name, hybrid.
Every run goes through the runner (diagrams/studies/runner.py) into OUT/results.csv.
"""

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.outputs import atomic_write_text
from contour_tracking.diagrams.studies.benchmark import (
    CONTROLLER_FILE,
    NO_FEEDFORWARD,
    choice_overrides,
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
BUDGET = 24  # runs per tunable controller, its defaults included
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


def candidates(tunable: Tunable, budget: int = BUDGET, seed: int = SEED) -> list[dict]:
    """The centre of every range (the registry's default gains), then budget − 1
    log-uniform draws (one generator per controller, seeded by its name, so adding a
    controller does not move another's draws)."""
    if not tunable.gains:
        return [{}]
    rng = np.random.default_rng([seed, *tunable.name.encode()])
    spans = list(tunable.gains.values())
    points = [{path: math.sqrt(low * high) for path, (low, high) in tunable.gains.items()}]
    for _ in range(budget - 1):
        u = rng.uniform(0.0, 1.0, len(spans))
        points.append(
            {
                path: float(low * (high / low) ** x)
                for (path, (low, high)), x in zip(tunable.gains.items(), u, strict=True)
            }
        )
    return points


def _overrides(tunable: Tunable, point: dict) -> list[str]:
    return [*tunable.base, *(f"{path}={value!r}" for path, value in point.items())]


def score(row: dict) -> float:
    """The procedure's score (module docstring); infinity for a run that is not ok."""
    force, tangential = row.get("force_error_rms [N]"), row.get("tangential_error_rms [m]")
    off_wall = row.get("time_off_wall [s]")
    if row.get("status") != "ok" or None in (force, tangential, off_wall):
        return math.inf
    return force + TANGENTIAL_WEIGHT * tangential + OFF_WALL_WEIGHT * off_wall


def controller_file(chosen: dict[str, list[str]], scores: dict[str, float]) -> str:
    lines = [
        "# The benchmark's controllers: name → the overrides that choose it and its gains.",
        "# Written by `contour tune` (diagrams/studies/tuning.py); the thesis's entries keep",
        "# Table 3.2.2's gains, the others are the tuning's winners on the thesis line",
        f"# ({TUNING_CASE}), score = RMS force error + {TANGENTIAL_WEIGHT:g} N/m · RMS e_s",
        f"# + {OFF_WALL_WEIGHT:g} N/s · time off the wall after first contact.",
        "controllers:",
    ]
    for name, overrides in chosen.items():
        note = f"  # score {scores[name]:.4f}" if name in scores else ""
        lines.append(f"  {name}:{note}")
        lines += [f"    - {json.dumps(o)}" for o in overrides]  # a JSON string is YAML
    return "\n".join(lines) + "\n"


TUNED_FILE = "controllers.yaml"  # in OUT: the tuned gains, a controller file


def check_budget(budget: int) -> None:
    """--budget at least 1, and its runs (budget × the tunable controllers) counted
    against runner.MAX_RUNS before any is listed."""
    check_count("--budget", budget)
    tuned = sum(1 for tunable in tunables() if tunable.gains)
    counted = f"{budget} × {tuned} tuned entries"
    check_run_count(budget * tuned, f"--budget = {budget}", counted)


def tune(out_dir: Path, budget: int = BUDGET, controller_path: Path | None = None, **options):
    """Runs every candidate (resuming OUT/results.csv), writes the controller file
    (default OUT/controllers.yaml); returns (chosen overrides, scores). The runs are
    counted first: at most runner.MAX_RUNS."""
    check_budget(budget)
    controller_path = Path(controller_path or Path(out_dir) / TUNED_FILE)
    jobs, meta = [], {}
    for tunable in tunables():
        if not tunable.gains:
            continue
        for i, point in enumerate(candidates(tunable, budget)):
            j = job(
                {"controller": tunable.name, "sample": i},
                (TUNING_CASE, _overrides(tunable, point)),
            )
            jobs.append(j)
            meta[j.key] = (tunable, point)
    outcome = run_jobs(jobs, out_dir, **options)
    with after_the_runs(outcome.path, len(outcome.rows), [controller_path]) as kept:
        best: dict[str, tuple[float, dict]] = {}
        for j, row in zip(jobs, outcome.rows, strict=True):
            tunable, point = meta[j.key]
            value = score(row)
            if tunable.name not in best or value < best[tunable.name][0]:
                best[tunable.name] = (value, point)
        chosen, scores = {}, {}
        for tunable in tunables():
            if tunable.name in best:
                scores[tunable.name], point = best[tunable.name]
                chosen[tunable.name] = _overrides(tunable, point)
            else:
                chosen[tunable.name] = list(tunable.base)
        kept.done(atomic_write_text(Path(controller_path), controller_file(chosen, scores)))
    return chosen, scores


def main(out_dir: str | None = None, budget: int = BUDGET, **options) -> int:
    """Tunes into OUT, never inside the installed package (module docstring)."""
    out = Path(out_dir or "out/tuning")
    chosen, scores = tune(out, budget, **options)
    for name, value in scores.items():
        print(f"{name}: score {value:.4f}")
    print(
        f"wrote {out / TUNED_FILE}; to ship these gains: cp {out / TUNED_FILE} {CONTROLLER_FILE}"
    )
    return 0
