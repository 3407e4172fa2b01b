"""`contour convergence`: where each reported number converges in the integrator's accuracy.

Runs every shipped scenario at each accuracy of ACCURACIES (decades, and the default;
error-controlled RK3, as the default) and judges the thesis's nine claims on the two
thesis scenarios at each.
Every number of diagrams.accuracy.quantities is compared with its value at the
tightest accuracy, TIGHT_ACCURACY, against its tolerance (diagrams.accuracy.TOLERANCES);
a claim's verdict must equal the tight run's and its margin hold to CLAIM_MARGIN.
Writes OUT/convergence.md (for each scenario the accuracy from which all of its numbers
hold, then every number at every accuracy) and the runs' table in OUT/convergence/
(results.csv, through the runner: a rerun runs only what it lacks). `contour
convergence --out docs` regenerates docs/convergence.md.
"""

from pathlib import Path

import numpy as np

from contour_tracking.diagrams.accuracy import TIGHT_ACCURACY, TOLERANCES, Tolerance
from contour_tracking.diagrams.scenario import DEFAULT_ACCURACY, known_scenarios
from contour_tracking.diagrams.studies.results_table import RESULTS
from contour_tracking.diagrams.studies.runner import after_the_runs, job, run_jobs

# Decades from 1e-3 to TIGHT_ACCURACY, and the default.
ACCURACIES = tuple(
    sorted({1e-3, 1e-4, 1e-5, 1e-6, 1e-7, TIGHT_ACCURACY, DEFAULT_ACCURACY}, reverse=True)
)
CHAPTERS = ("thesis_ch3", "thesis_ch4")  # the constant-gain run, then the fuzzy one
CLAIM_MARGIN = Tolerance(
    "0.05 of the criterion's threshold: the numbers a margin is made of each hold to "
    "their own tolerance, Γ's 5 % the loosest",
    absolute=0.05,
)


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value[-1].tolist()  # a path (the tuner's Γ): its final value in the table
    return value


def quantities_row(scenario) -> dict:
    """Every reported number of one run (diagrams.accuracy.quantities), in the worker."""
    from contour_tracking.diagrams.accuracy import quantities
    from contour_tracking.diagrams.build import simulate

    result = simulate(scenario)
    flat = quantities(result)
    return {
        "status": flat["status"],
        "message": "",
        "quantities": {k: _jsonable(v) for k, v in flat.items()},
    }


def claims_row(constant, fuzzy) -> dict:
    """The nine claims' verdicts and margins under the report's window, in the worker."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.studies.claims import all_claims

    claims = all_claims(simulate(constant).logs, simulate(fuzzy).logs)
    return {
        "status": "ok",
        "message": "",
        "claims": [c.claim for c in claims],
        "holds": [bool(c.holds) for c in claims],
        "margins": [c.margin for c in claims],
    }


def compare_claims(ours: dict, tight: dict) -> list[bool]:
    """Per claim: the verdict equals the tight run's and the margin holds to CLAIM_MARGIN
    (`ours` and `tight` are claims_row's rows)."""
    return [
        h == th and CLAIM_MARGIN.allows(m, tm)
        for h, th, m, tm in zip(
            ours["holds"], tight["holds"], ours["margins"], tight["margins"], strict=True
        )
    ]


def _label(accuracy: float) -> str:
    """1e-3, 3e-7: the accuracy as its mantissa and exponent."""
    mantissa, exponent = f"{accuracy:e}".split("e")
    return f"{float(mantissa):g}e{int(exponent)}"


def run_study(out_dir, scenarios=None, **options) -> tuple[dict, dict]:
    """({scenario: {accuracy: quantities}}, {accuracy: claims row}); `options` go to
    runner.run_jobs."""
    scenarios = scenarios or known_scenarios()
    over = {a: [f"simulator.accuracy={_label(a)}"] for a in ACCURACIES}
    runs = [(s, a) for s in scenarios for a in ACCURACIES]
    jobs = [job({"scenario": s, "accuracy": _label(a)}, (s, over[a])) for s, a in runs]
    rows = run_jobs(
        jobs, Path(out_dir) / "runs", worker=quantities_row, columns=("quantities",), **options
    )
    rows.require_no_failures()
    claim_jobs = [
        job({"accuracy": _label(a)}, *((c, over[a]) for c in CHAPTERS)) for a in ACCURACIES
    ]
    claim_rows = run_jobs(
        claim_jobs,
        Path(out_dir) / "claims",
        worker=claims_row,
        columns=("claims", "holds", "margins"),
        **options,
    )
    claim_rows.require_no_failures()
    table: dict = {}
    for (s, a), row in zip(runs, rows.rows, strict=True):
        table.setdefault(s, {})[a] = row["quantities"]
    return table, dict(zip(ACCURACIES, claim_rows.rows, strict=True))


def converged_from(values: dict, holds) -> float | None:
    """The loosest accuracy from which `holds(value)` is true at it and every tighter one."""
    loosest = None
    for accuracy in reversed(ACCURACIES):
        if not holds(values[accuracy]):
            break
        loosest = accuracy
    return loosest


def _cell(value) -> str:
    if value is None:
        return "–"
    if isinstance(value, bool | str | int):
        return str(value)
    if isinstance(value, list):
        return ", ".join(_cell(v) for v in value)
    return f"{value:.5g}"


def _scenario_section(name: str, runs: dict) -> tuple[str, float | None]:
    reference = runs[TIGHT_ACCURACY]
    names = list(dict.fromkeys(k for a in ACCURACIES for k in runs[a]))
    lines, overall = [], []
    for q in names:
        values = {a: runs[a].get(q) for a in ACCURACIES}
        ok = {a: TOLERANCES[q].allows(values[a], reference.get(q)) for a in ACCURACIES}
        start = converged_from(ok, bool)
        overall.append(start)
        cells = " | ".join(
            _cell(values[a]) if ok[a] else f"**{_cell(values[a])}**" for a in ACCURACIES
        )
        lines.append(f"| {q} | {cells} | {_label(start) if start else 'never'} |")
    start = None if None in overall else min(overall)
    head = (
        f"### {name}\n\n| quantity | "
        + " | ".join(_label(a) for a in ACCURACIES)
        + " | holds from |\n"
        + "|---" * (len(ACCURACIES) + 2)
        + "|\n"
    )
    return head + "\n".join(lines) + "\n", start


def _claims_section(claim_rows: dict) -> str:
    reference = claim_rows[TIGHT_ACCURACY]
    texts = reference["claims"]
    ok = {a: compare_claims(claim_rows[a], reference) for a in ACCURACIES}
    lines = []
    for i, text in enumerate(texts):
        cells = []
        for a in ACCURACIES:
            row = claim_rows[a]
            cell = f"{'holds' if row['holds'][i] else 'fails'} ({_cell(row['margins'][i])})"
            cells.append(cell if ok[a][i] else f"**{cell}**")
        start = converged_from({a: ok[a][i] for a in ACCURACIES}, bool)
        lines.append(f"| {text} | {' | '.join(cells)} | {_label(start) if start else 'never'} |")
    return (
        "| claim | "
        + " | ".join(_label(a) for a in ACCURACIES)
        + " | holds from |\n"
        + "|---" * (len(ACCURACIES) + 2)
        + "|\n"
        + "\n".join(lines)
        + "\n"
    )


def markdown(table: dict, claim_rows: dict) -> str:
    sections = {name: _scenario_section(name, runs) for name, runs in table.items()}
    summary = "\n".join(
        f"| {name} | {_label(start) if start else 'never'} |"
        for name, (_, start) in sections.items()
    )
    tolerances = "\n".join(
        f"| {name} | {t.reason} |"
        for name, t in {**TOLERANCES, "claim margin": CLAIM_MARGIN}.items()
    )
    return (
        "# Convergence in the integrator's accuracy\n\n"
        "Generated by `contour convergence` (diagrams/studies/convergence.py); regenerate "
        "rather than edit.\n\n"
        "Every shipped scenario at each accuracy (error-controlled RK3; `simulator.accuracy`), "
        f"each reported number against its value at {_label(TIGHT_ACCURACY)} and its "
        "tolerance (diagrams/accuracy.py, listed at the end). A number in **bold** is outside "
        "its tolerance; *holds from* is the loosest accuracy from which it holds at every "
        "tighter one. Lists are per joint (base, elbow) or per PID term (U_PID_V, U_PID_F); "
        "the tuner's Γ is shown by its final value (Γ1, Γ2) and compared as a path in "
        f"tests/test_accuracy.py. The shipped default is {_label(DEFAULT_ACCURACY)}.\n\n"
        "| scenario | every number holds from |\n|---|---|\n"
        + summary
        + "\n\n## The nine claims (thesis_ch3 constant, thesis_ch4 fuzzy)\n\n"
        "Verdict and margin (how far from flipping, as a fraction of the criterion's "
        "threshold; > 0 holds) under the report's window.\n\n"
        + _claims_section(claim_rows)
        + "\n## Every number of every scenario\n\n"
        + "\n".join(text for text, _ in sections.values())
        + "\n## Tolerances\n\n| quantity | tolerance and why |\n|---|---|\n"
        + tolerances
        + "\n"
    )


def main(out_dir: str | None = None, **options) -> int:
    from contour_tracking.diagrams.outputs import atomic_write_text

    out = Path(out_dir or "out")
    table, claim_rows = run_study(out / "convergence", **options)
    target = out / "convergence.md"
    runs = len(table) * len(ACCURACIES)
    with after_the_runs(out / "convergence" / "runs" / RESULTS, runs, [target]) as kept:
        text = markdown(table, claim_rows)
        kept.done(atomic_write_text(target, text))
    print(text.split("\n## The nine claims")[0])
    print(f"wrote {target} and convergence/")
    return 0
