"""How firm each thesis claim is: its verdict over the calibration's admissible settings.

The calibration (diagrams/studies/calibration.py) fixes the unknowns (friction, start pose,
derivative cut-off) at one point of its grid, chosen on chapter 3 alone. Many other
points fit chapter 3 nearly as well and are just as stable. This study runs both thesis
experiments at every admissible point and judges the nine claims (diagrams/studies/claims.py)
there, under each statistics-window rule (claims.WINDOW_RULES): a claim that holds at
the calibrated point but in few admissible settings is a fragile verdict, and one that
fails there but holds in most is a corner case of the calibration. Nothing is retuned:
chapter 4 is judged at each setting as predicted.

Writes `claim_robustness.md` (each claim's share of settings, per window rule; how many
claims hold together; the pairs of claims that hold together nowhere) and
`claim_robustness.json` (every setting's verdicts). Each setting is one runner job
(diagrams/studies/runner.py) whose row is the verdict columns, in claim_robustness/
results.csv beside them, so a rerun runs only what the table lacks. `contour
study-claims` writes out/; regenerate the copy in docs/ with `--out docs`.
"""

import itertools
import json
import time
from pathlib import Path

from contour_tracking.diagrams.studies.results_table import RESULTS, RUN_TIME
from contour_tracking.diagrams.studies.runner import RunnerError, after_the_runs, job, run_jobs

# What `contour calibrate` writes by default; the repo's record is docs/calibration.json.
DEFAULT_CALIBRATION = Path("out") / "calibration.json"
CHAPTERS = ("thesis_ch3", "thesis_ch4")


def admissible_settings(calibration: dict) -> list[dict]:
    """The calibration's admissible grid points, as its rows give them."""
    keys = calibration["grid"].keys()
    return [{k: row[k] for k in keys} for row in calibration["rows"] if row["admissible"]]


def _column(label: str) -> str:
    return f"holds from {label}"  # the nine verdicts, in claim order


def judge_setting(constant, fuzzy) -> dict:
    """Both thesis experiments (loaded scenarios) at one setting, every claim under every
    window rule (what each worker runs): a row of one verdict column per window rule;
    status diverged when either run did (its claims judged on the logs up to then)."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.studies.claims import WINDOW_RULES, all_claims

    runs = dict(zip(CHAPTERS, (simulate(constant), simulate(fuzzy)), strict=True))
    diverged = [f"{n}: {r.diverged}" for n, r in runs.items() if r.diverged is not None]
    logs = [r.logs for r in runs.values()]
    return {
        "status": "diverged" if diverged else "ok",
        "message": "; ".join(diverged),
        **{
            _column(label): [bool(c.holds) for c in all_claims(*logs, rule)]
            for label, rule in WINDOW_RULES
        },
    }


def run_study(settings: list[dict], out_dir, extra=(), **options) -> list[dict]:
    """judge_setting at every setting into OUT/results.csv, `extra` overrides applied to
    every run after the setting's (`options` go to runner.run_jobs); {"setting",
    "verdicts": {rule label: [holds, ...]}, "diverged"} in setting order."""
    from contour_tracking.diagrams.studies.calibration import overrides
    from contour_tracking.diagrams.studies.claims import WINDOW_RULES

    jobs = [job(s, *((name, [*overrides(s), *extra]) for name in CHAPTERS)) for s in settings]
    columns = [_column(label) for label, _ in WINDOW_RULES]
    outcome = run_jobs(jobs, out_dir, worker=judge_setting, columns=columns, **options)
    outcome.require_no_failures()
    return [
        {
            "setting": setting,
            "verdicts": {label: row[_column(label)] for label, _ in WINDOW_RULES},
            "diverged": row["message"] or None,  # which run diverged, and when
            "run_time": row[RUN_TIME],  # s in its worker, both runs
        }
        for setting, row in zip(settings, outcome.rows, strict=True)
    ]


def shares(results: list[dict], label: str) -> list[float]:
    """Per claim, the fraction of settings where it holds under window rule `label`."""
    table = [r["verdicts"][label] for r in results]
    return [sum(column) / len(table) for column in zip(*table, strict=True)]


def held_counts(results: list[dict], label: str) -> dict[int, int]:
    """How many settings make exactly n claims hold, for each n."""
    counts: dict[int, int] = {}
    for r in results:
        n = sum(r["verdicts"][label])
        counts[n] = counts.get(n, 0) + 1
    return dict(sorted(counts.items()))


def never_holding(results: list[dict], label: str) -> list[int]:
    """Indices of the claims that hold in no setting."""
    return [i for i, share in enumerate(shares(results, label)) if share == 0.0]


def never_together(results: list[dict], label: str) -> list[tuple[int, int]]:
    """Pairs (i, j) of claims that each hold in some setting but together in none."""
    table = [r["verdicts"][label] for r in results]
    nowhere = set(never_holding(results, label))
    candidates = [i for i in range(len(table[0])) if i not in nowhere]
    return [
        (i, j)
        for i, j in itertools.combinations(candidates, 2)
        if not any(row[i] and row[j] for row in table)
    ]


def _markdown(results: list[dict], claims, chosen: dict, wall_time: float) -> str:
    from contour_tracking.diagrams.studies.claims import WINDOW_RULES

    labels = [label for label, _ in WINDOW_RULES]
    headline = labels[0]
    at_chosen = next(
        (r for r in results if all(r["setting"][k] == chosen[k] for k in r["setting"])), None
    )
    head = (
        "| ch. | claim | at the calibrated point | "
        + " | ".join(f"share, window from {label}" for label in labels)
        + " |\n"
        + "|---" * (3 + len(labels))
        + "|\n"
    )
    per_rule = {label: shares(results, label) for label in labels}
    lines = []
    for i, c in enumerate(claims):
        here = (
            "–"
            if at_chosen is None
            else ("holds" if at_chosen["verdicts"][headline][i] else "**fails**")
        )
        cells = " | ".join(f"{per_rule[label][i]:.0%}" for label in labels)
        lines.append(f"| {c.chapter} | {c.claim} | {here} | {cells} |")
    counts = held_counts(results, headline)
    count_text = ", ".join(f"{n} claims in {k}" for n, k in counts.items())
    pairs = never_together(results, headline)
    pair_text = (
        "\n".join(f"- {claims[i].claim} **and** {claims[j].claim}" for i, j in pairs)
        if pairs
        else "- none: every pair holds together in at least one setting"
    )
    nowhere = never_holding(results, headline)
    nowhere_text = (
        "Claims that hold in no setting: "
        + "; ".join(f"“{claims[i].claim}”" for i in nowhere)
        + ".\n\n"
        if nowhere
        else ""
    )
    diverged = [r for r in results if r["diverged"]]
    return (
        "# How firm the thesis claims are\n\n"
        "Generated by `contour study-claims` (diagrams/studies/claim_robustness.py); regenerate "
        "rather than edit.\n\n"
        f"Both thesis experiments were run at each of the calibration's {len(results)} "
        "admissible settings (docs/calibration.md: friction × start pose × derivative "
        "cut-off, stable with smooth torques and stable neighbouring cut-offs), and the "
        "nine claims judged at each by the report's criteria (diagrams/studies/claims.py), with "
        "no retuning. A share is the fraction of those settings in which the claim "
        "holds. The first window rule is the report's; the others move only where the "
        "statistics start, so a claim whose share moves with them hangs on the window. "
        f"{len(diverged)} settings had a run that diverged; their claims are judged on "
        f"the logs up to then. The {2 * len(results)} runs took "
        f"{sum(r['run_time'] for r in results):.0f} s of worker time in all (this call: "
        f"{wall_time:.0f} s of wall time, running what its table lacked).\n\n"
        + head
        + "\n".join(lines)
        + "\n\n"
        + f"## Claims that hold together (window from {headline})\n\n"
        + f"Settings by the number of claims that hold: {count_text}. At most "
        + f"{max(counts)} of the {len(claims)} hold in any one setting.\n\n"
        + nowhere_text
        + "Pairs of the other claims that each hold somewhere but together nowhere:\n\n"
        + pair_text
        + "\n"
    )


def write_outputs(
    out: Path,
    results: list[dict],
    claims,
    chosen: dict,
    wall_time: float,
    workers: int,
    kept,
    extra=(),
) -> str:
    """claim_robustness.md and .json in `out`, each marked done in `kept` (a KeptSoFar)
    once written; returns the markdown."""
    from contour_tracking.diagrams.outputs import atomic_write_text

    text = _markdown(results, claims, chosen, wall_time)
    if extra:
        text = text.replace("\n\n|", f"\n\nEvery run with {', '.join(extra)}.\n\n|", 1)
    record = {
        "overrides": list(extra),
        "claims": [c.claim for c in claims],
        "settings": len(results),
        "results": results,
        "wall_time": wall_time,
        "workers": workers,
    }
    kept.done(atomic_write_text(out / "claim_robustness.md", text))
    kept.done(
        atomic_write_text(out / "claim_robustness.json", json.dumps(record, indent=2) + "\n")
    )
    return text


def main(
    out_dir: str | None = None, calibration_path: str | None = None, extra=(), **options
) -> int:
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.scenario import load_scenario
    from contour_tracking.diagrams.studies.claims import all_claims

    path = Path(calibration_path or DEFAULT_CALIBRATION)
    if not path.is_file():
        raise RunnerError(
            f"no calibration at {str(path)!r}: run `contour calibrate` first, or give "
            "--calibration FILE (the repo's is docs/calibration.json)"
        )
    calibration = json.loads(path.read_text())
    settings = admissible_settings(calibration)
    out = Path(out_dir or "out")
    workers = options.get("workers", 2)
    start = time.perf_counter()
    results = run_study(settings, out / "claim_robustness", extra, **options)
    wall_time = time.perf_counter() - start
    table = out / "claim_robustness" / RESULTS
    outputs = [out / "claim_robustness.md", out / "claim_robustness.json"]
    with after_the_runs(table, len(results), outputs) as kept:
        # The claims' wording, from the calibrated point's own runs.
        claims = all_claims(
            simulate(load_scenario("thesis_ch3")).logs, simulate(load_scenario("thesis_ch4")).logs
        )
        text = write_outputs(
            out, results, claims, calibration["chosen"], wall_time, workers, kept, extra
        )
    print(text)
    return 0
