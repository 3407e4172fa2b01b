"""The fuzzy tuner against its peers (docs/model.md §16): `contour study-peers`.

Two comparisons, each through the runner (diagrams/studies/runner.py), one row a run:

1. **The repeated task.** thesis_ch4's arm, wall and references, the move done PASSES
   times back and forth, with every feedforward choice of the registry (the model-based
   friction feedforward also 50 % off both ways, the thesis's constant gains and no
   feedforward). Each pass's RMS force error and RMS e_s over its cruise
   (systems/references.py pass_windows): whether a choice learns from one pass to the
   next, and where it ends.
2. **The claim study's settings.** At each of the calibration's admissible settings
   (docs/calibration.json: friction, start pose, derivative cut-off), thesis_ch4 with
   the fuzzy tuner and with each peer; for each peer the share of settings in which the
   fuzzy tuner has the lower force error, tangential error and Γ of τ, under each of
   the claim study's window rules (claims.WINDOW_RULES). `--settings N` takes every
   k-th admissible setting so that N are run (all of them by default).

Writes OUT/tuner_peers.md, OUT/tuner_peers_passes.png and the runs' tables in
OUT/tuner_peers/ (passes/, settings/); `--out docs` regenerates the repository's copy.
"""

import json
import math
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.studies.results_table import RESULTS
from contour_tracking.diagrams.studies.runner import after_the_runs, job, run_jobs
from contour_tracking.systems.choices import FEEDFORWARD

SCENARIO = "thesis_ch4"
PASSES = 4
FRICTION_MODEL_SCALES = (0.5, 1.5)  # the friction model off by 50 %, both ways
METRICS = ("force", "tangential", "gamma_tau")  # what the shares compare, lower is better


def peers(controllers: dict[str, list[str]] | None = None) -> list[tuple[str, list[str]]]:
    """(label, overrides) of every registered feedforward choice, the fuzzy tuner first:
    each at the gains `contour tune` found for it (its `hybrid_<name>_tuned` entry of
    diagrams/controllers.yaml, labelled "(tuned)") where it has one, else at its
    defaults; the fuzzy tuner also at its thesis parameters, and the friction model also
    50 % off both ways (its parameters are the model's, nothing to tune)."""
    from contour_tracking.diagrams.studies.benchmark import load_controllers

    tuned = load_controllers() if controllers is None else controllers
    found = []
    for choice in FEEDFORWARD:
        defaults = [f"feedforward=!{choice.tag} {{}}"]
        entry = tuned.get(f"hybrid_{choice.name}_tuned")
        if entry is None or choice.name == "fuzzy":
            found.append((choice.name, defaults))
        if entry is not None:
            found.append((f"{choice.name} (tuned)", list(entry)))
        if choice.name == "friction_model":
            found += [
                (f"friction_model ×{s:g}", [f"feedforward=!{choice.tag} {{scale: {s}}}"])
                for s in FRICTION_MODEL_SCALES
            ]
    found.sort(key=lambda peer: not peer[0].startswith("fuzzy"))  # the fuzzy tuner first
    return found


def _repeated(passes: int) -> list[str]:
    """Overrides for the repeated task: `passes` passes and a run that ends 0.5 s after
    the last (each pass 6 s at the thesis's references, 0.5 s of dwell between)."""
    return [f"references.passes={passes}", f"duration={passes * 6.5}"]


def _rms(values: np.ndarray) -> float | None:
    return float(np.sqrt(np.mean(values**2))) if values.size else None


def pass_row(scenario) -> dict:
    """One run of the repeated task: per pass, RMS(F_ref − F_N) and RMS(e_s) over its
    cruise (what each worker runs)."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.systems.references import pass_windows

    result = simulate(scenario)
    logs, errors = result.logs, []
    for start, end in pass_windows(scenario.references):
        window = (logs["t"] >= start) & (logs["t"] < end)
        errors.append([_rms((logs["F_ref"] - logs["F_N"])[window]), _rms(logs["e_s"][window])])
    diverged = result.diverged is not None
    return {
        "status": "diverged" if diverged else "ok",
        "message": str(result.diverged) if diverged else "",
        "passes": errors,
    }


def window_errors(logs: dict) -> list[list[float | None]]:
    """[force RMS, e_s RMS, Γ of τ (both joints)] from each claim window rule's start on."""
    from contour_tracking.diagrams.studies.claims import WINDOW_RULES, window_start
    from contour_tracking.systems.chattering import chattering_of_samples

    found = []
    for _, rule in WINDOW_RULES:
        start = window_start(logs, rule)
        if start is None:
            found.append([None, None, None])
            continue
        window = logs["t"] >= start
        tau = logs["tau"][window]
        gamma = float(chattering_of_samples(tau)[-1].sum()) if tau.size else None
        force = _rms((logs["F_ref"] - logs["F_N"])[window])
        found.append([force, _rms(logs["e_s"][window]), gamma])
    return found


def setting_row(*scenarios) -> dict:
    """Every peer at one setting (what each worker runs): each run's window_errors."""
    from contour_tracking.diagrams.build import simulate

    values, diverged = [], []
    for scenario in scenarios:
        result = simulate(scenario)
        if result.diverged is not None:
            diverged.append(str(result.diverged))
        values.append(window_errors(result.logs))
    return {
        "status": "diverged" if diverged else "ok",
        "message": "; ".join(diverged),
        "errors": values,
    }


def run_passes(out_dir, passes: int = PASSES, **options) -> dict[str, list]:
    """The repeated task with every peer; label → per-pass [force, e_s]."""
    labelled = peers()
    jobs = [
        job({"feedforward": label}, (SCENARIO, [*_repeated(passes), *ov]))
        for label, ov in labelled
    ]
    outcome = run_jobs(jobs, out_dir, worker=pass_row, columns=("passes",), **options)
    outcome.require_no_failures()
    return {label: row["passes"] for (label, _), row in zip(labelled, outcome.rows, strict=True)}


def sampled(settings: list[dict], count: int | None) -> list[dict]:
    """Every k-th setting so that `count` remain (all of them for None)."""
    if count is None or count >= len(settings):
        return settings
    step = len(settings) / count
    return [settings[math.floor(i * step)] for i in range(count)]


def setting_specs(setting: dict, labelled: list[tuple[str, list[str]]]) -> list[tuple]:
    """(scenario, overrides) of each peer at one setting: the peer's overrides first, so
    that a tuned entry's `controller=!... {}` does not undo the setting's cut-off."""
    from contour_tracking.diagrams.studies.calibration import overrides

    return [(SCENARIO, [*ov, *overrides(setting)]) for _, ov in labelled]


def run_settings(settings: list[dict], out_dir, **options) -> list[list]:
    """Every peer at every setting; per setting, per peer, window_errors."""
    labelled = peers()
    jobs = [job(s, *setting_specs(s, labelled)) for s in settings]
    outcome = run_jobs(jobs, out_dir, worker=setting_row, columns=("errors",), **options)
    outcome.require_no_failures()
    return [row["errors"] for row in outcome.rows]


def shares(results: list[list], labels: list[str]) -> dict[str, list[list[float | None]]]:
    """peer label → per window rule, per metric: the share of settings in which the
    fuzzy tuner (labels[0]) has the strictly lower value; a setting where either has no
    window counts against the fuzzy tuner."""
    found = {}
    for p, label in enumerate(labels[1:], start=1):
        per_rule = []
        for r in range(len(results[0][0])):
            row = []
            for m in range(len(METRICS)):
                wins = 0
                for setting in results:
                    fuzzy, peer = setting[0][r][m], setting[p][r][m]
                    wins += fuzzy is not None and peer is not None and fuzzy < peer
                row.append(wins / len(results))
            per_rule.append(row)
        found[label] = per_rule
    return found


# What each kind of peer does (docs/model.md §16 states each law), for the report.
MECHANISM = {
    "fuzzy": "moves k_V, k_F by the rule base from |e| and Γ (eq. 4.2-4.3)",
    "constant": "the thesis's constant k_V = k_F = 1.5 (Table 3.2.1)",
    "none": "no feedforward: the PID terms alone",
    "gradient": "moves k_V, k_F along e·r, normalised (the MIT rule)",
    "friction_model": "cancels the joints' friction from its model",
    "adaptive_friction": "cancels the Coulomb levels it estimates online",
    "disturbance_observer": "cancels the lumped disturbance the momentum observer sees",
    "iterative_learning": "replays a force correction learned per bin between passes",
}


def _cell(value, fmt=".3f") -> str:
    return "—" if value is None else format(value, fmt)


def _passes_table(passes: dict[str, list]) -> str:
    count = len(next(iter(passes.values())))
    head = "| feedforward | " + " | ".join(f"pass {i + 1}" for i in range(count)) + " |\n"
    head += "|---" * (count + 1) + "|\n"
    lines = [
        f"| {label} | "
        + " | ".join(
            f"{_cell(f)} N, {_cell(None if e is None else 1e3 * e, '.2f')} mm" for f, e in rows
        )
        + " |"
        for label, rows in passes.items()
    ]
    return head + "\n".join(lines) + "\n"


def _shares_table(found: dict, rules: list[str]) -> str:
    head = "| peer | window | " + " | ".join(f"fuzzy beats it on {m}" for m in METRICS) + " |\n"
    head += "|---" * (2 + len(METRICS)) + "|\n"
    lines = [
        f"| {label} | {rule} | " + " | ".join(f"{100 * s:.0f} %" for s in row) + " |"
        for label, per_rule in found.items()
        for rule, row in zip(rules, per_rule, strict=True)
    ]
    return head + "\n".join(lines) + "\n"


def _paragraphs(passes: dict[str, list], found: dict | None) -> str:
    fuzzy_last = passes["fuzzy"][-1][0]
    text = []
    for label, rows in passes.items():
        first, last = rows[0][0], rows[-1][0]
        kind = MECHANISM.get(label.split(" ")[0], "")
        sentence = (
            f"- **{label}** ({kind}): force error {_cell(first)} N in pass 1, "
            f"{_cell(last)} N in pass {len(rows)}"
        )
        if label != "fuzzy" and None not in (last, fuzzy_last):
            better = "below" if last < fuzzy_last else "above"
            sentence += f", {better} the fuzzy tuner's {_cell(fuzzy_last)} N there"
        if found is not None and label in found:
            force, tangential, gamma = found[label][0]
            sentence += (
                f"; the fuzzy tuner beats it in {100 * force:.0f} % of the settings on force "
                f"error, {100 * tangential:.0f} % on e_s and {100 * gamma:.0f} % on Γ of τ "
                "(headline window)"
            )
        text.append(sentence + ".")
    return "\n".join(text) + "\n"


def _figure(passes: dict[str, list], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.2))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    styles = ["-", "--", "-.", ":"]
    for i, (label, rows) in enumerate(passes.items()):
        force = [np.nan if f is None else f for f, _ in rows]
        ax.plot(range(1, len(rows) + 1), force, marker="o", ls=styles[i % 4], label=label)
    ax.set_xlabel("pass (odd: forward, even: back)")
    ax.set_ylabel("RMS force error over the pass's cruise [N]")
    ax.set_title("Repeated task on the thesis wall: error per pass")
    ax.set_xticks(range(1, len(next(iter(passes.values()))) + 1))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.0, 0.5))
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(
    out_dir: str | None = None,
    passes: int = PASSES,
    settings: int | None = None,
    calibration: str | None = None,
    **options,
) -> int:
    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text
    from contour_tracking.diagrams.studies.claim_robustness import (
        DEFAULT_CALIBRATION,
        admissible_settings,
    )
    from contour_tracking.diagrams.studies.claims import WINDOW_RULES

    out = Path(out_dir or "out")
    per_pass = run_passes(out / "tuner_peers" / "passes", passes, **options)
    record = json.loads(Path(calibration or DEFAULT_CALIBRATION).read_text())
    chosen = sampled(admissible_settings(record), settings)
    results = run_settings(chosen, out / "tuner_peers" / "settings", **options)
    found = shares(results, [label for label, _ in peers()])
    markdown, figure = out / "tuner_peers.md", out / "tuner_peers_passes.png"
    rows = len(per_pass) + len(results)
    with after_the_runs(
        out / "tuner_peers" / "settings" / RESULTS, rows, [markdown, figure]
    ) as kept:
        rules = [label for label, _ in WINDOW_RULES]
        total = len(admissible_settings(record))
        text = (
            "# The fuzzy tuner against its peers\n\n"
            "Generated by `contour study-peers` (diagrams/studies/tuner_peers.py); the "
            "peers' laws are in docs/model.md §16. Each peer that declares gains runs at the "
            "gains `contour tune` found for it (diagrams/controllers.yaml, the same "
            'procedure and budget as the controllers: "(tuned)"); the fuzzy tuner also '
            "at its thesis parameters, against which the shares are counted; the others "
            "at their defaults (the friction model's parameters are the model's; the "
            "iterative learning learns between passes, which a one-pass tuning run "
            "cannot see).\n\n"
            f"## The repeated task\n\n{SCENARIO}, the 5 cm move done {passes} times back "
            "and forth (0.5 s at rest between passes). RMS force error and RMS e_s over "
            "each pass's cruise at constant speed.\n\n"
            + _passes_table(per_pass)
            + f"\n![error per pass]({figure.name})\n\n"
            f"## Over the calibration's admissible settings\n\n{len(chosen)} of the "
            f"{total} admissible settings"
            + (" (every one)" if len(chosen) == total else " (every k-th, evenly spread)")
            + f", {SCENARIO} with each feedforward: the share of settings in which the "
            "fuzzy tuner's value is strictly lower, from each window rule's start to the "
            "end of the run.\n\n"
            + _shares_table(found, rules)
            + "\n## Each peer\n\n"
            + _paragraphs(per_pass, found)
        )
        kept.done(atomic_write_text(markdown, text))
        kept.done(atomic_write(figure, lambda tmp: _figure(per_pass, tmp)))
    print(f"wrote {markdown}")
    return 0
