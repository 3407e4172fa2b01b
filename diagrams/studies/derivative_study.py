"""The thesis's k_Df = 0.1 at 2 ms: raw difference vs low-pass cut-offs (docs/model.md §8.2).

Runs both thesis scenarios with the raw one-step difference, with a first-order low-pass
filter at each cut-off of CUTOFFS, and with the derivative term off (k_Df = 0) as the
reference, and writes `derivative_study.md` (a table) and `derivative_study.png`.

A run counts as stable when its first-contact bouncing ends and the tool never leaves
the wall after it, and the normal force's standard deviation over the last 2 s is below
STABLE_FORCE_STD (diagrams.metrics.stability, the criterion the calibration's
admissibility rule uses too). The runs go through the runner (diagrams/studies/runner.py):
`contour study-derivative` writes out/derivative_study.md and .png, the runs' table in
out/derivative_study/ (results.csv: a rerun runs only what it lacks); docs/ only with
`--out docs`.
"""

import math
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.metrics import SETTLED_CONTACT, STABILITY_ROW, STABLE_FORCE_STD
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.results_table import RESULTS
from contour_tracking.diagrams.studies.runner import (
    SIMULATION_ROW,
    after_the_runs,
    job,
    judged_row,
    run_jobs,
)

CUTOFFS = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 15.0, 20.0, 50.0, 100.0, 200.0]  # Hz
SCENARIOS = ["thesis_ch3", "thesis_ch4"]


def _variants() -> list[tuple[str, list[str]]]:
    variants = [("no derivative (k_Df = 0)", ["controller.k_Df=0"])]
    variants.append(("raw difference", ["controller.derivative=!RawDifference {}"]))
    variants += [
        (f"{c:g} Hz", [f"controller.derivative=!LowPassDerivative {{cutoff: {c}}}"])
        for c in CUTOFFS
    ]
    return variants


COLUMNS = (*SIMULATION_ROW, *(c.name for c in STABILITY_ROW))


def derivative_row(scenario) -> dict:
    """One run's row and its stability verdict, in the worker."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.metrics import compute_metrics

    result = simulate(scenario)
    diverged = result.diverged is not None
    metrics = compute_metrics(result.logs, diverged=diverged, torque_limits=result.torque_limits)
    return judged_row(result, metrics)


def run_study(out_dir, overrides: list[str] | tuple = (), **options) -> list[dict]:
    """Every scenario × variant into OUT/results.csv; `overrides` (e.g. a candidate
    friction and start pose) are applied to every run before the variant's own.
    `options` go to runner.run_jobs (workers, scheduler, retry_failed, progress)."""
    jobs = [
        job({"scenario": s, "variant": label}, (s, [*overrides, *ov]))
        for s in SCENARIOS
        for label, ov in _variants()
    ]
    outcome = run_jobs(jobs, out_dir, worker=derivative_row, columns=COLUMNS, **options)
    outcome.require_no_failures()
    return outcome.rows


def stable_band(rows: list[dict]) -> tuple[float, float] | None:
    """(lowest, highest) cut-off of the widest run of consecutive grid cut-offs that are
    stable in both scenarios, or None when none is."""
    stable = [all(r["stable"] for r in rows if r["variant"] == f"{c:g} Hz") for c in CUTOFFS]
    runs, current = [], []
    for cutoff, ok in zip(CUTOFFS, stable, strict=True):
        current = [*current, cutoff] if ok else []
        if current:
            runs.append(current)
    if not runs:
        return None
    band = max(runs, key=lambda r: math.log(r[-1] / r[0]))
    return band[0], band[-1]


def _table(rows: list[dict]) -> str:
    shown = {  # column → format
        "impact_peak [N]": ".1f",
        "F_N_min [N]": ".2f",
        "F_N_max [N]": ".2f",
        "force_error_rms [N]": ".3f",
        "F_N_std_last_2s [N]": ".3f",
    }
    head = (
        "| scenario | variant | status | lift_offs | "
        + " | ".join(shown)
        + " | stable |\n"
        + "|---" * (5 + len(shown))
        + "|\n"
    )

    def num(value, fmt):
        return "—" if value is None else format(value, fmt)

    lines = [
        f"| {r['scenario']} | {r['variant']} | {r['status']} | {r['lift_offs']} | "
        + " | ".join(num(r[k], fmt) for k, fmt in shown.items())
        + f" | {'yes' if r['stable'] else '**no**'} |"
        + (f" {r['message']}" if r["status"] == "diverged" else "")
        for r in rows
    ]
    return head + "\n".join(lines) + "\n"


def _figure(rows: list[dict], path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4))  # on its own Agg canvas: no pyplot state
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    for scenario, marker in zip(SCENARIOS, "os", strict=True):
        mine = {r["variant"]: r for r in rows if r["scenario"] == scenario}
        errors = [mine[f"{c:g} Hz"]["force_error_rms [N]"] for c in CUTOFFS]
        errors = [np.nan if e is None else e for e in errors]  # no contact in the window
        (line,) = ax.plot(CUTOFFS, errors, marker=marker, label=f"{scenario}, low-pass")
        ax.axhline(
            mine["raw difference"]["force_error_rms [N]"] or np.nan,
            color=line.get_color(),
            ls="--",
            label=f"{scenario}, raw difference",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("derivative low-pass cut-off [Hz]")
    ax.set_ylabel("normal force RMS error after first contact [N]")
    ax.set_title("k_Df = 0.1 at T = 2 ms: the derivative filter's cut-off")
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(out_dir: str | None = None, **options) -> int:
    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text

    out = Path(out_dir or "out")
    rows = run_study(out / "derivative_study", **options)
    markdown, figure = out / "derivative_study.md", out / "derivative_study.png"
    with after_the_runs(out / "derivative_study" / RESULTS, len(rows), [markdown, figure]) as kept:
        band = stable_band(rows)
        default = load_scenario(SCENARIOS[0]).controller.derivative
        cutoff = getattr(default, "cutoff", None)
        if band is None:
            verdict = "\nNo cut-off on the grid is stable in both scenarios.\n"
        else:
            inside = cutoff is not None and band[0] <= cutoff <= band[1]
            verdict = (
                f"\nStable in both scenarios: {band[0]:g} to {band[1]:g} Hz. The default cut-off, "
                f"{cutoff:g} Hz (chosen by the calibration, docs/calibration.md), lies "
                f"{'inside' if inside else '**outside**'} that band.\n"
            )
        text = (
            "# Derivative filter study\n\n"
            "Generated by `contour study-derivative` (diagrams/studies/derivative_study.py). "
            "Thesis gains (Table 3.2.2, k_Df = 0.1) at the 2 ms sampling period; each scenario "
            "with its other defaults. *Stable*: the first-contact bouncing ends (a landing that "
            f"holds for {SETTLED_CONTACT:g} s), the tool never leaves the wall after it, and "
            "F_N's standard deviation over the last 2 s is below "
            f"{STABLE_FORCE_STD} N.\n\n" + _table(rows) + verdict
        )
        kept.done(atomic_write_text(markdown, text))
        kept.done(atomic_write(figure, lambda tmp: _figure(rows, tmp)))
    print(text)
    print(f"wrote {out}/derivative_study.md, .png and derivative_study/{RESULTS}")
    return 0
