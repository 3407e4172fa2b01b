"""`contour ablate FILE`: named variants of one scenario, run side by side and compared.

An ablation file lists the variants as override lists on one scenario:

    scenario: thesis_ch4
    common: ["duration=10"]          # applied to every variant first
    variants:
      fuzzy: []
      constant_1.5: ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"]

It writes one run folder per variant (log.npz, metrics.json, scenario.yaml; replaced
whole, as `contour run` replaces its folder: outputs.write_run_folder), and the
comparison: comparison.md and comparison.csv (the metrics side by side) and overlaid
plots of the normal force error and the tangential error.
"""

import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.metrics import (
    SETTLE_AFTER_BOUNCING,
    contact_events,
    statistics_start,
)
from contour_tracking.diagrams.outputs import (
    EXIT_DIVERGED,
    atomic_write,
    atomic_write_text,
    plain_name,
    read_metrics,
    write_run_folder,
)
from contour_tracking.diagrams.scenario import ScenarioError
from contour_tracking.diagrams.studies.results_table import write_table
from contour_tracking.diagrams.studies.runner import (
    SIMULATION_ROW,
    STUDY_FILES,
    after_the_runs,
    job,
    result_row,
    run_jobs,
)
from contour_tracking.diagrams.typed_yaml import typed_from_file

OVERLAY_FORMATS = ("png", "svg", "pdf")
ERRORS = ("force", "tangential")  # the overlaid plots, OUT/<error>_error.<format>
# What the study writes in OUT beside the variants' folders: no variant is named so.
TAKEN = {
    **STUDY_FILES,
    "comparison.md": "the comparison",
    "comparison.csv": "the comparison's table",
    **{f"{e}_error.{f}": f"the {e} error plot" for e in ERRORS for f in OVERLAY_FORMATS},
}


@dataclass
class AblationPlan:
    scenario: str = "thesis_ch4"  # a scenario name or a YAML file
    common: list[str] = field(default_factory=list)  # overrides for every variant
    variants: dict[str, list[str]] = field(default_factory=dict)  # name → overrides


def load_plan(path) -> AblationPlan:
    plan = typed_from_file(path, AblationPlan)
    if not plan.variants:
        raise ScenarioError(f"{path}: variants: at least one variant is needed")
    check_names(plan, f"{path}: variants")
    return plan


def check_names(plan: AblationPlan, where: str = "variants") -> None:
    """Each variant's name is its folder under --out: a plain name (outputs.plain_name),
    none of what the study writes there itself (TAKEN), and no two the same but for
    case."""
    seen: dict[str, str] = {}
    for name in plan.variants:
        plain_name(name, where, ScenarioError, seen, TAKEN)


def run_variant(scenario, folder: str) -> dict:
    """One variant in its worker: simulate, write its folder whole, return its row."""
    from contour_tracking.diagrams.build import simulate

    result = simulate(scenario)
    return result_row(result, write_run_folder(result, scenario, Path(folder)))


def _markdown(rows: list[dict], plan: AblationPlan) -> str:
    keys = list(rows[0])

    def cell(value):
        if value is None:
            return "—"
        return f"{value:.4g}" if isinstance(value, float) else str(value)

    lines = [
        f"# Ablation of {plan.scenario}",
        "",
        f"Statistics from {SETTLE_AFTER_BOUNCING:g} s after the first-contact bouncing "
        "ends; status, lift_offs and impact_peak from first contact (diagrams/metrics.py "
        "ROW).",
        "",
        "| " + " | ".join(keys) + " |",
        "|" + "---|" * len(keys),
    ]
    lines += ["| " + " | ".join(cell(r[k]) for k in keys) + " |" for r in rows]
    lines += ["", "| variant | overrides |", "|---|---|"]
    lines += [
        f"| {n} | `{'; '.join(plan.common + o) or '(none)'}` |" for n, o in plan.variants.items()
    ]
    return "\n".join(lines) + "\n"


def _overlay_figure(logs_by_variant: dict[str, dict], error: str):
    """The variants' `error` ("force": F_ref − F_N, "tangential": e_s) over time, each
    from the start of its statistics window (metrics.statistics_start: the end of the
    first-contact bouncing + SETTLE_AFTER_BOUNCING), where its table's numbers start;
    the x axis from the earliest of those starts. A variant whose bouncing never ends
    has no window: it is drawn from that earliest start too (over its whole log if no
    variant has a window), and its legend entry says so."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    label, compute = {
        "force": ("normal force error F_ref − F_N [N]", lambda g: g["F_ref"] - g["F_N"]),
        "tangential": ("tangential position error [m]", lambda g: g["e_s"]),
    }[error]
    figure = Figure(figsize=(8, 4.5))
    FigureCanvasAgg(figure)
    ax = figure.add_subplot()
    starts = {name: statistics_start(contact_events(g)) for name, g in logs_by_variant.items()}
    windowed = [s for s in starts.values() if s is not None]
    earliest = min(windowed) if windowed else None
    shown = []
    for name, logs in logs_by_variant.items():
        start = starts[name] if starts[name] is not None else earliest
        keep = logs["t"] >= start if start is not None else np.ones(logs["t"].shape, bool)
        values = compute(logs)[keep]
        note = "" if starts[name] is not None else " (no statistics window)"
        ax.plot(logs["t"][keep], values, label=name + note, linewidth=1.0)
        shown.append(values)
    if any(v.size for v in shown):
        low = np.min([v.min() for v in shown if v.size])
        high = np.max([v.max() for v in shown if v.size])
        pad = 0.1 * (high - low) or 1e-6
        ax.set_ylim(low - pad, high + pad)
    if earliest is not None:
        ax.set_xlim(left=earliest)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel(label)
    ax.axhline(0.0, color="k", linewidth=0.5)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    quantity = label.split(" [")[0]
    quantity = quantity[0].upper() + quantity[1:]  # not capitalize(): keep F_ref, F_N
    if earliest is None:
        ax.set_title(f"{quantity}, whole run\n(no variant's first-contact bouncing ends)")
    else:
        ax.set_title(
            f"{quantity}, from the statistics window's start\n"
            f"({SETTLE_AFTER_BOUNCING:g} s after the first-contact bouncing ends)"
        )
    figure.tight_layout()
    return figure


def _overlay(logs_by_variant: dict[str, dict], error: str, path: Path, fmt: str = "png") -> None:
    _overlay_figure(logs_by_variant, error).savefig(path, dpi=110, format=fmt)


def run_ablation(plan: AblationPlan, out_dir: Path, fmt: str = "png", **options) -> list[dict]:
    """One folder per variant, comparison.md and .csv, overlaid error plots as `fmt`
    files (OVERLAY_FORMATS); `options` go to runner.run_jobs (workers, scheduler,
    retry_failed, progress)."""
    if fmt not in OVERLAY_FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(OVERLAY_FORMATS)}, got {fmt!r}")
    check_names(plan)
    out_dir = Path(out_dir)
    jobs = [
        job({"variant": name}, (plan.scenario, plan.common + o), args=(str(out_dir / name),))
        for name, o in plan.variants.items()
    ]
    outcome = run_jobs(jobs, out_dir, worker=run_variant, **options)
    outcome.require_no_failures()
    rows = [{k: r[k] for k in ("variant", *SIMULATION_ROW)} for r in outcome.rows]
    markdown, table = out_dir / "comparison.md", out_dir / "comparison.csv"
    plots = {error: out_dir / f"{error}_error.{fmt}" for error in ERRORS}
    folders = f"the {len(rows)} variants' folders in {out_dir}"
    with after_the_runs(
        outcome.path, len(rows), [markdown, table, *plots.values()], [folders]
    ) as kept:
        kept.done(atomic_write_text(markdown, _markdown(rows, plan)))
        write_table(table, list(rows[0]), rows)
        kept.done(table)
        logs = {name: read_log(out_dir / name / "log.npz") for name in plan.variants}
        for error, path in plots.items():
            kept.done(atomic_write(path, lambda tmp, e=error: _overlay(logs, e, tmp, fmt)))
    return rows


def main(plan_path: str, out_dir: str | None = None, fmt: str = "png", **options) -> int:
    plan = load_plan(plan_path)
    out = Path(out_dir or Path("out") / Path(plan_path).stem)
    rows = run_ablation(plan, out, fmt, **options)
    print((out / "comparison.md").read_text())
    print(f"wrote {out}/")
    diverged = [r["variant"] for r in rows if r["status"] == "diverged"]
    for name in diverged:  # when and why, as `contour run` says it
        why = read_metrics(out / name)["diverged"]
        print(
            f"error: variant {name}: {why}; its logs up to then are in {out / name}",
            file=sys.stderr,
        )
    return EXIT_DIVERGED if diverged else 0
