"""Calibrating the unknowns against the chapter 3 numbers only (docs/model.md §8.2, §14.6, §15).

The thesis gives neither the joints' Coulomb friction, the start pose, nor how the
derivative of the force error is taken (the low-pass cut-off the 2 ms loop needs). This
study runs thesis_ch3 at every point of GRID (Fc1, Fc2, start tip, elbow sign, cut-off),
scores each run by how far its normal-force and y-error ranges after first contact lie
from the ranges the thesis's chapter 3 text gives (THESIS), and picks the lowest score
among the *admissible* points: those whose run is stable (diagrams.metrics.stability,
the derivative study's criterion) with smooth torques (chapter 3's own claim, measured
by diagrams.metrics.torque_smoothness), and stays stable at both neighbouring cut-offs
of the grid, so that the choice sits inside the stable band and not on its edge. Chapter 4 is
not looked at: it is predicted afterwards with the chosen values and no further tuning.

Writes `calibration.md` (method, top settings, the unconstrained best, what no setting
matches), `calibration.json` (every row and the chosen setting) and `calibration.png`
(the score over Fc1 × Fc2 at the chosen start pose and cut-off); the runs go through
the runner (diagrams/studies/runner.py) into calibration/results.csv beside them, so a
rerun runs only what the table lacks. `contour calibrate` writes out/; regenerate the
copy in docs/ with `contour calibrate --out docs`.
"""

import itertools
import json
import math
import time
from pathlib import Path

from contour_tracking.diagrams.metrics import STABILITY_ROW
from contour_tracking.diagrams.studies.results_table import RESULTS, RUN_TIME
from contour_tracking.diagrams.studies.runner import (
    SIMULATION_ROW,
    after_the_runs,
    job,
    judged_row,
    run_jobs,
)

SCENARIO = "thesis_ch3"
GRID = {
    "Fc1": [0.0, 0.25, 0.5, 1.0, 2.0, 4.0],  # N·m, base-joint Coulomb friction
    "Fc2": [0.0, 0.1, 0.2, 0.4, 0.8],  # N·m, elbow Coulomb friction
    "tip": [(0.47, 0.0), (0.47, 0.2), (0.47, 0.35)],  # m, start, 3 cm off the wall x = 0.5
    "elbow_sign": [1, -1],  # +1: q2 > 0, −1: q2 < 0
    "cutoff": [2.0, 3.0, 4.0, 5.0, 6.0],  # Hz, first-order low-pass on the derivative
}
# Chapter 3's text: "the actual normal force varies between 7.8 and 12.9" N, and the y
# "error varies between −0.01 and 0.01 meters".
F_MIN, F_MAX = "F_N_min [N]", "F_N_max [N]"  # diagrams.metrics.ROW's names
E_MIN, E_MAX = "tangential_error_min [m]", "tangential_error_max [m]"
THESIS = {F_MIN: 7.8, F_MAX: 12.9, E_MIN: -0.01, E_MAX: 0.01}
# Each deviation is measured in units of the thesis's own range of that quantity.
SCALE = {
    F_MIN: THESIS[F_MAX] - THESIS[F_MIN],  # 5.1 N
    F_MAX: THESIS[F_MAX] - THESIS[F_MIN],
    E_MIN: THESIS[E_MAX] - THESIS[E_MIN],  # 0.02 m
    E_MAX: THESIS[E_MAX] - THESIS[E_MIN],
}
QUANTITIES = list(THESIS)
UNITS = {k: k.split("[")[1].rstrip("]") for k in QUANTITIES}
TERMS = {k: "term_" + k.split(" ")[0] for k in QUANTITIES}  # dimensionless: no unit
STD = STABILITY_ROW[0].name  # F_N's standard deviation over the last 2 s
SMOOTHNESS = {  # torque_smoothness' keys → row names
    "smooth_torques": "smooth_torques",
    "torque_gamma_early": "torque_gamma_early [N·m]",
    "torque_gamma_late": "torque_gamma_late [N·m]",
}
COLUMNS = (*SIMULATION_ROW, *(c.name for c in STABILITY_ROW), *SMOOTHNESS.values())
COLUMNS += (*TERMS.values(), "mismatch")
TOP = 10  # rows in the markdown table
OTHERS = ("Fc1", "Fc2", "tip", "elbow_sign")  # the unknowns besides the cut-off


def score(ours: dict, diverged: bool = False) -> dict[str, float]:
    """The mismatch's terms ((ours − thesis)/range)², one per thesis number (QUANTITIES,
    the keys of `ours`), and their sum.

    A diverged run, or one that never reaches the metrics window (a number is None),
    scores inf in every term.
    """
    if diverged or any(ours[k] is None for k in QUANTITIES):
        terms = {TERMS[k]: math.inf for k in QUANTITIES}
    else:
        terms = {TERMS[k]: ((ours[k] - THESIS[k]) / SCALE[k]) ** 2 for k in QUANTITIES}
    return {**terms, "mismatch": sum(terms.values())}


def settings() -> list[dict]:
    """Every grid point, in grid order."""
    keys = list(GRID)
    return [dict(zip(keys, values, strict=True)) for values in itertools.product(*GRID.values())]


def derivative_override(cutoff: float) -> str:
    return f"controller.derivative=!LowPassDerivative {{cutoff: {float(cutoff)!r}}}"


def overrides(setting: dict) -> list[str]:
    """The setting as `--set` strings: friction, start pose and derivative cut-off."""
    tip = setting["tip"]
    return [
        f"friction.Fc1={setting['Fc1']}",
        f"friction.Fc2={setting['Fc2']}",
        f"start.tip=[{tip[0]}, {tip[1]}]",
        f"start.elbow_sign={setting['elbow_sign']}",
        derivative_override(setting["cutoff"]),
    ]


def calibration_row(scenario) -> dict:
    """One run's row, stability, torque smoothness and score, in the worker."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.metrics import compute_metrics, torque_smoothness

    result = simulate(scenario)
    metrics = compute_metrics(
        result.logs, diverged=result.diverged is not None, torque_limits=result.torque_limits
    )
    row = judged_row(result, metrics)
    smooth = torque_smoothness(result.logs, metrics)
    return {
        **row,
        **{name: smooth[key] for key, name in SMOOTHNESS.items()},
        **score(row, diverged=row["status"] == "diverged"),
    }


def run_study(out_dir, **options) -> list[dict]:
    """Every grid point run into OUT/results.csv and scored, marked admissible or not;
    `options` go to runner.run_jobs (workers, scheduler, retry_failed, progress)."""
    grid = settings()
    jobs = [job(s, (SCENARIO, overrides(s))) for s in grid]
    outcome = run_jobs(jobs, out_dir, worker=calibration_row, columns=COLUMNS, **options)
    outcome.require_no_failures()
    rows = [{**row, **s, "tip": list(s["tip"])} for s, row in zip(grid, outcome.rows, strict=True)]
    return mark_admissible(rows)


def _others(row: dict) -> tuple:
    return tuple(tuple(row[k]) if k == "tip" else row[k] for k in OTHERS)


def mark_admissible(rows: list[dict], cutoffs: list[float] | None = None) -> list[dict]:
    """Copies of the rows with `admissible` (bool) and `refused` (why not, or None).

    A row is admissible when its run is stable, its torques are smooth (chapter 3: "the
    control torques are smooth", diagrams.metrics.torque_smoothness), and the runs at
    both neighbouring cut-offs of `cutoffs` (default GRID["cutoff"]), with the same
    friction and start pose, are stable too. The lowest and highest cut-offs have one
    neighbour only, so they are never admissible; a neighbour missing from `rows` counts
    as unstable.
    """
    cutoffs = sorted(GRID["cutoff"] if cutoffs is None else cutoffs)
    stable = {(_others(r), r["cutoff"]): bool(r["stable"]) for r in rows}
    out = []
    for r in rows:
        i = cutoffs.index(r["cutoff"])
        if not r["stable"]:
            refused = "unstable"
        elif not r.get("smooth_torques", True):
            refused = "torques chatter"  # chapter 3: "the control torques are smooth"
        elif i == 0 or i == len(cutoffs) - 1:
            refused = "end of the cut-off grid"
        else:
            bad = [c for c in (cutoffs[i - 1], cutoffs[i + 1]) if not stable.get((_others(r), c))]
            refused = "unstable at " + " and ".join(f"{c:g} Hz" for c in bad) if bad else None
        out.append({**r, "admissible": refused is None, "refused": refused})
    return out


def choose(rows: list[dict]) -> dict | None:
    """The row with the lowest finite mismatch (the first in grid order on a tie)."""
    finite = [r for r in rows if math.isfinite(r["mismatch"])]
    return min(finite, key=lambda r: r["mismatch"]) if finite else None


def choose_admissible(rows: list[dict]) -> dict | None:
    """The calibration's choice: the lowest finite mismatch among admissible rows."""
    return choose([r for r in rows if r["admissible"]])


def ranked(rows: list[dict]) -> list[dict]:
    return sorted(rows, key=lambda r: r["mismatch"])


def _setting_text(r: dict) -> str:
    return (
        f"Fc1 = {r['Fc1']:g} N·m, Fc2 = {r['Fc2']:g} N·m, start tip "
        f"({r['tip'][0]:g}, {r['tip'][1]:g}) m, elbow sign {r['elbow_sign']:+d}, "
        f"derivative cut-off {r['cutoff']:g} Hz"
    )


def _cell(value, fmt):
    return "–" if value is None else format(value, fmt)


def _table(rows: list[dict]) -> str:
    head = (
        "| rank | Fc1 [N·m] | Fc2 [N·m] | start tip [m] | elbow | cut-off [Hz] | "
        + " | ".join([*QUANTITIES, *TERMS.values(), "mismatch", STD])
        + " | status | lift_offs | admissible |\n"
        + "|---" * 19
        + "|\n"
    )
    lines = [
        f"| {i} | {r['Fc1']:g} | {r['Fc2']:g} | ({r['tip'][0]:g}, {r['tip'][1]:g}) "
        f"| {r['elbow_sign']:+d} | {r['cutoff']:g} | {_cell(r[F_MIN], '.2f')} "
        f"| {_cell(r[F_MAX], '.2f')} | {_cell(r[E_MIN], '.4f')} "
        f"| {_cell(r[E_MAX], '.4f')} | "
        + " | ".join(f"{r[TERMS[k]]:.3f}" for k in QUANTITIES)
        + f" | {r['mismatch']:.3f} | {r[STD]:.3f} | {r['status']} "
        + f"| {r['lift_offs']} | "
        + ("yes" if r["admissible"] else f"no ({r['refused']})")
        + " |"
        + (f" {r['message']}" if r["status"] == "diverged" else "")
        for i, r in enumerate(rows, start=1)
    ]
    return head + "\n".join(lines) + "\n"


def _numbers_table(chosen: dict, other: dict | None = None, other_name: str = "") -> str:
    """The chosen setting's four numbers beside the thesis's (and another row's)."""
    extra = f" {other_name} | term |" if other else ""
    head = "| number | thesis | chosen setting | term |" + extra + "\n"
    head += "|---" * (4 + (2 if other else 0)) + "|\n"
    lines = []
    for k in QUANTITIES:
        fmt = ".2f" if UNITS[k] == "N" else ".4f"
        line = (
            f"| {k} [{UNITS[k]}] | {THESIS[k]:g} | {_cell(chosen[k], fmt)} "
            f"| {chosen[TERMS[k]]:.3f} |"
        )
        if other:
            line += f" {_cell(other[k], fmt)} | {other[TERMS[k]]:.3f} |"
        lines.append(line)
    total = f"| mismatch | 0 | | {chosen['mismatch']:.3f} |"
    if other:
        total += f" | {other['mismatch']:.3f} |"
    return head + "\n".join([*lines, total]) + "\n"


def reach(rows: list[dict]) -> dict[str, dict]:
    """For each thesis number: our range over the scored runs among `rows`, whether the
    thesis number lies inside it, and the smallest term any of them achieves."""
    finite = [r for r in rows if math.isfinite(r["mismatch"])]
    out = {}
    for k in QUANTITIES:
        values = [r[k] for r in finite]
        low, high = (min(values), max(values)) if values else (None, None)
        out[k] = {
            "grid_min": low,
            "grid_max": high,
            "thesis_inside": bool(values) and low <= THESIS[k] <= high,
            "best_term": min((r[TERMS[k]] for r in finite), default=math.inf),
        }
    return out


def _reach_text(rows: list[dict]) -> str:
    """Each thesis number against our range over all scored runs and over the admissible
    points, and a sentence for each number the admissible points cannot reach."""
    everything, admissible = reach(rows), reach([r for r in rows if r["admissible"]])
    head = (
        "| number | thesis | range, all scored runs | range, admissible points "
        "| inside (admissible) | smallest term (admissible) |\n" + "|---" * 6 + "|\n"
    )

    def span(r, k):
        if r["grid_min"] is None:
            return "–"
        fmt = ".2f" if UNITS[k] == "N" else ".4f"
        return f"{format(r['grid_min'], fmt)} to {format(r['grid_max'], fmt)} {UNITS[k]}"

    lines, sentences = [], []
    for k in QUANTITIES:
        a = admissible[k]
        lines.append(
            f"| {k} | {THESIS[k]:g} {UNITS[k]} | {span(everything[k], k)} | {span(a, k)} "
            f"| {'yes' if a['thesis_inside'] else '**no**'} | {a['best_term']:.3f} |"
        )
        if a["grid_min"] is not None and not a["thesis_inside"]:
            where = (
                "even over all scored runs, stable or not"
                if not everything[k]["thesis_inside"]
                else "although some inadmissible runs do"
            )
            sentences.append(
                f"- **No admissible setting matches the thesis's {k} = {THESIS[k]:g} "
                f"{UNITS[k]}** ({where}); the smallest {k} term an admissible point "
                f"reaches is {a['best_term']:.3f}."
            )
    if not sentences:
        sentences.append("- Every thesis number lies inside the admissible points' range.")
    return head + "\n".join(lines) + "\n\n" + "\n".join(sentences) + "\n"


def stability_counts(rows: list[dict]) -> dict:
    """Stable / unstable runs, the unstable ones by cause, and admissible points."""
    unstable = [r for r in rows if not r["stable"]]
    return {
        "runs": len(rows),
        "stable": len(rows) - len(unstable),
        "unstable": len(unstable),
        "diverged": sum(r["status"] == "diverged" for r in unstable),
        "lost_contact": sum(r["status"] in ("never_touched", "lost_contact") for r in unstable),
        "oscillating": sum(r["status"] == "ok" for r in unstable),
        "admissible": sum(r["admissible"] for r in rows),
    }


def _stability_text(rows: list[dict]) -> str:
    from contour_tracking.diagrams.metrics import STABLE_FORCE_STD

    c = stability_counts(rows)
    head = (
        "| cut-off [Hz] | runs | stable | diverged | lost contact "
        f"| F_N std ≥ {STABLE_FORCE_STD:g} N | admissible |\n" + "|---" * 7 + "|\n"
    )
    lines = []
    for cutoff in GRID["cutoff"]:
        k = stability_counts([r for r in rows if r["cutoff"] == cutoff])
        lines.append(
            f"| {cutoff:g} | {k['runs']} | {k['stable']} | {k['diverged']} "
            f"| {k['lost_contact']} | {k['oscillating']} | {k['admissible']} |"
        )
    lines.append(
        f"| all | {c['runs']} | {c['stable']} | {c['diverged']} | {c['lost_contact']} "
        f"| {c['oscillating']} | {c['admissible']} |"
    )
    return (
        f"{c['stable']} of {c['runs']} runs are stable and {c['unstable']} unstable "
        f"({c['diverged']} diverged, {c['lost_contact']} lose the wall, "
        f"{c['oscillating']} keep it but end in an oscillation with F_N std ≥ "
        f"{STABLE_FORCE_STD:g} N); {c['admissible']} of the {c['runs']} grid points are "
        "admissible.\n\n" + head + "\n".join(lines) + "\n"
    )


def _best_per_pose(rows: list[dict]) -> str:
    """The lowest admissible mismatch at each start pose and elbow sign, so the reader
    sees how decisive the start pose is."""
    head = (
        "| start tip [m] | elbow | best Fc1 [N·m] | best Fc2 [N·m] | cut-off [Hz] | "
        + " | ".join(QUANTITIES)
        + " | mismatch |\n"
        + "|---" * 10
        + "|\n"
    )
    lines = []
    for tip, elbow in itertools.product(GRID["tip"], GRID["elbow_sign"]):
        mine = [r for r in rows if r["tip"] == list(tip) and r["elbow_sign"] == elbow]
        best = choose_admissible(mine)
        if best is None:
            lines.append(
                f"| ({tip[0]:g}, {tip[1]:g}) | {elbow:+d} | – | – | – | – | – | – | – "
                "| none admissible |"
            )
            continue
        lines.append(
            f"| ({tip[0]:g}, {tip[1]:g}) | {elbow:+d} | {best['Fc1']:g} | {best['Fc2']:g} "
            f"| {best['cutoff']:g} | {best[F_MIN]:.2f} | {best[F_MAX]:.2f} "
            f"| {best[E_MIN]:.4f} | {best[E_MAX]:.4f} | {best['mismatch']:.3f} |"
        )
    return head + "\n".join(lines) + "\n"


def _slice(rows: list[dict], chosen: dict | None) -> tuple[dict, list[dict]]:
    """The heat map's slice: the chosen start pose and cut-off (or the grid's first)."""
    where = (
        {k: chosen[k] for k in ("tip", "elbow_sign", "cutoff")}
        if chosen
        else {"tip": list(GRID["tip"][0]), "elbow_sign": GRID["elbow_sign"][0], "cutoff": 4.0}
    )
    return where, [r for r in rows if all(r[k] == v for k, v in where.items())]


def _panel(ax, cells: list[dict], norm, chosen: dict | None, with_cutoff: bool):
    """One Fc1 × Fc2 heat map of the cells' mismatch, inadmissible cells hatched grey,
    the chosen cell outlined red; `with_cutoff` labels each cell with its cut-off."""
    import numpy as np
    from matplotlib.patches import Rectangle

    grid = np.full((len(GRID["Fc2"]), len(GRID["Fc1"])), np.nan)
    for r in cells:
        if math.isfinite(r["mismatch"]):
            grid[GRID["Fc2"].index(r["Fc2"]), GRID["Fc1"].index(r["Fc1"])] = r["mismatch"]
    image = ax.imshow(np.ma.masked_invalid(grid), origin="lower", cmap="viridis_r", norm=norm)
    short = {
        "unstable": "unstable",
        "end of the cut-off grid": "grid end",
        "torques chatter": "chatter",
    }
    for r in cells:
        j, i = GRID["Fc1"].index(r["Fc1"]), GRID["Fc2"].index(r["Fc2"])
        value = grid[i, j]
        label = "diverged" if np.isnan(value) else f"{value:.2f}"
        if with_cutoff:
            label += f"\nat {r['cutoff']:g} Hz"
        color = "k"
        if not r["admissible"]:
            ax.add_patch(
                Rectangle(
                    (j - 0.5, i - 0.5), 1, 1, fc=(0.6, 0.6, 0.6, 0.85), ec="0.3", hatch="///"
                )
            )
            label += "\n" + short.get(
                r["refused"], r["refused"].removeprefix("unstable at ") + " unstable"
            )
        elif norm is not None and not np.isnan(value) and norm(value) > 0.6:
            color = "w"
        ax.text(j, i, label, ha="center", va="center", fontsize=7, color=color)
    if chosen is not None and any(r is chosen for r in cells):
        j, i = GRID["Fc1"].index(chosen["Fc1"]), GRID["Fc2"].index(chosen["Fc2"])
        ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, ec="red", lw=2.5))
    ax.set_xticks(range(len(GRID["Fc1"])), [f"{v:g}" for v in GRID["Fc1"]])
    ax.set_yticks(range(len(GRID["Fc2"])), [f"{v:g}" for v in GRID["Fc2"]])
    ax.set_xlabel("Fc1, base-joint Coulomb friction [N·m]")
    ax.set_ylabel("Fc2, elbow Coulomb friction [N·m]")
    return image


def _figure(rows: list[dict], chosen: dict | None, path: Path) -> None:
    """Left: the mismatch over Fc1 × Fc2 at the chosen start pose and cut-off. Right: at
    the same pose, each cell's lowest mismatch over all cut-offs (unconstrained), so the
    reader sees where the admissibility rule bites."""
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    where, cells = _slice(rows, chosen)
    pose = [r for r in rows if r["tip"] == where["tip"] and r["elbow_sign"] == where["elbow_sign"]]
    best = [
        choose([r for r in pose if r["Fc1"] == a and r["Fc2"] == b]) or {}
        for a, b in itertools.product(GRID["Fc1"], GRID["Fc2"])
    ]
    best = [r for r in best if r]
    values = np.array([r["mismatch"] for r in [*cells, *best]], dtype=float)
    positive = values[np.isfinite(values) & (values > 0)]
    norm = LogNorm(positive.min(), positive.max()) if positive.size else None
    fig = Figure(figsize=(14.5, 5.6))  # on its own Agg canvas: no pyplot state
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2)
    image = _panel(left, cells, norm, chosen, with_cutoff=False)
    _panel(right, best, norm, chosen, with_cutoff=True)
    tip = where["tip"]
    pose_text = f"start tip ({tip[0]:g}, {tip[1]:g}) m, elbow {where['elbow_sign']:+d}"
    left.set_title(f"Mismatch at cut-off {where['cutoff']:g} Hz", fontsize=10)
    right.set_title("Each cell's lowest mismatch over the cut-offs (unconstrained)", fontsize=10)
    fig.suptitle(
        f"Chapter 3 calibration at {pose_text}; grey, hatched: inadmissible"
        + ("; red: chosen setting" if chosen else ""),
        fontsize=11,
    )
    fig.colorbar(image, ax=[left, right], label="mismatch (sum of squared range-units) [–]")
    fig.savefig(path, dpi=110, bbox_inches="tight")


def _plain(value):
    """JSON-safe: inf (a diverged run's score) becomes null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_plain(v) for v in value]
    return value


def _difference_text(best: dict, chosen: dict) -> str:
    """How the unconstrained best differs from the chosen setting."""
    if best is chosen or all(best[k] == chosen[k] for k in (*OTHERS, "cutoff")):
        return (
            "The unconstrained best is the chosen setting itself: the admissibility rule "
            "costs nothing here.\n"
        )
    units = {"Fc1": " N·m", "Fc2": " N·m", "elbow_sign": "", "cutoff": " Hz"}
    changed = []
    for k in (*OTHERS, "cutoff"):
        if best[k] != chosen[k]:
            if k == "tip":
                a, b = best[k], chosen[k]
                changed.append(f"start tip ({a[0]:g}, {a[1]:g}) → ({b[0]:g}, {b[1]:g}) m")
            else:
                changed.append(f"{k} {best[k]:g} → {chosen[k]:g}{units[k]}")
    return (
        f"The unconstrained best (lowest mismatch over all {len(GRID['cutoff'])}-cut-off "
        f"grid points, stable or not) is **{_setting_text(best)}**, mismatch "
        f"{best['mismatch']:.3f}, F_N {_cell(best[F_MIN], '.2f')}-"
        f"{_cell(best[F_MAX], '.2f')} N. It is refused: {best['refused']}. From it to "
        f"the chosen setting: {'; '.join(changed)}; the mismatch rises by "
        f"{chosen['mismatch'] - best['mismatch']:.3f} (to {chosen['mismatch']:.3f}), which "
        "is what the robustness requirement costs.\n\n"
        + _numbers_table(chosen, best, "unconstrained best")
    )


WIDE_BAND = SCALE[F_MIN] / 2  # N, half the thesis's force band: a "wide" band


def band_widths(rows: list[dict]) -> dict[str, dict]:
    """F_max − F_min [N] by group of stable runs: admissible, next to an unstable
    neighbour cut-off, and at the end of the cut-off grid; for each the number of runs,
    the mean and median width, and the share wider than WIDE_BAND."""
    import statistics

    groups = {
        "admissible": [r for r in rows if r["admissible"]],
        "unstable_neighbour": [
            r for r in rows if r["stable"] and (r["refused"] or "").startswith("unstable at")
        ],
        "grid_end": [r for r in rows if r["stable"] and r["refused"] == "end of the cut-off grid"],
    }
    out = {}
    for name, group in groups.items():
        widths = [r[F_MAX] - r[F_MIN] for r in group if math.isfinite(r["mismatch"])]
        out[name] = {
            "runs": len(widths),
            "mean": statistics.mean(widths) if widths else None,
            "median": statistics.median(widths) if widths else None,
            "share_wide": sum(w > WIDE_BAND for w in widths) / len(widths) if widths else None,
        }
    return out


def _band_width_text(rows: list[dict]) -> str:
    w = band_widths(rows)
    if any(g["runs"] == 0 for g in w.values()):
        return ""
    top = ranked([r for r in rows if math.isfinite(r["mismatch"])])[:TOP]
    refused = sum(not r["admissible"] for r in top)

    def text(g):
        return (
            f"{g['share_wide']:.0%} of the {g['runs']} (mean {g['mean']:.2f} N, median "
            f"{g['median']:.2f} N)"
        )

    return (
        f"On this grid, among the stable runs, the F_N band is wider than {WIDE_BAND:g} N "
        f"(half the thesis's band) for {text(w['unstable_neighbour'])} next to an unstable "
        f"neighbour cut-off, {text(w['grid_end'])} at the end cut-offs, and only "
        f"{text(w['admissible'])} admissible points; {refused} of the {len(top)} "
        "lowest-mismatch grid points are inadmissible."
    )


def _across_cutoffs(rows: list[dict], chosen: dict) -> str:
    """The chosen friction and start pose at every cut-off of the grid."""
    mine = sorted((r for r in rows if _others(r) == _others(chosen)), key=lambda r: r["cutoff"])
    head = (
        "| cut-off [Hz] | "
        + " | ".join([*QUANTITIES, "mismatch", STD])
        + " | stable | admissible |\n"
        + "|---" * 9
        + "|\n"
    )
    lines = [
        f"| {r['cutoff']:g} | {_cell(r[F_MIN], '.2f')} | {_cell(r[F_MAX], '.2f')} "
        f"| {_cell(r[E_MIN], '.4f')} | {_cell(r[E_MAX], '.4f')} | {r['mismatch']:.3f} "
        f"| {r[STD]:.3f} | {'yes' if r['stable'] else '**no**'} | "
        + ("yes" if r["admissible"] else f"no ({r['refused']})")
        + " |"
        for r in mine
    ]
    return head + "\n".join(lines) + "\n"


def _flank_text(rows: list[dict], chosen: dict) -> str:
    """The chosen point's F_N band beside its neighbours' at the same friction and pose:
    the admissibility rule guarantees a one-step margin, not the band's middle."""
    by_cutoff = {r["cutoff"]: r for r in rows if _others(r) == _others(chosen)}
    cutoffs = sorted(GRID["cutoff"])
    i = cutoffs.index(chosen["cutoff"])
    near = [by_cutoff.get(c) for c in cutoffs[max(i - 1, 0) : i + 2]]
    if any(r is None or r[F_MIN] is None for r in near):
        return ""
    parts = ", ".join(f"{r[F_MAX] - r[F_MIN]:.2f} N at {r['cutoff']:g} Hz" for r in near)
    return (
        f"\nThe F_N band at this friction and pose is {parts}. The admissibility rule "
        "guarantees a stable run one grid step (1 Hz) either side of the chosen cut-off, "
        "not that the choice is the middle of the stable band; the derivative study's "
        "wider cut-off grid, run at these values, tells how far inside the band it lies.\n"
    )


def _markdown(rows: list[dict], chosen: dict | None, wall_time: float, workers: int) -> str:
    from contour_tracking.diagrams.metrics import (
        SETTLE_AFTER_BOUNCING,
        SETTLED_CONTACT,
        SMOOTH_GROWTH,
        STABILITY_TAIL,
        STABLE_FORCE_STD,
    )

    best = choose(rows)
    admissible = [r for r in rows if r["admissible"]]
    grid_text = "\n".join(
        [
            "- Fc1 (base joint) ∈ {" + ", ".join(f"{v:g}" for v in GRID["Fc1"]) + "} N·m",
            "- Fc2 (elbow) ∈ {" + ", ".join(f"{v:g}" for v in GRID["Fc2"]) + "} N·m",
            "- start tip ∈ {"
            + ", ".join(f"({x:g}, {y:g})" for x, y in GRID["tip"])
            + "} m, all at rest 3 cm off the wall x = 0.5 m",
            "- elbow sign ∈ {" + ", ".join(f"{v:+d}" for v in GRID["elbow_sign"]) + "}",
            "- derivative: first-order low-pass, cut-off ∈ {"
            + ", ".join(f"{v:g}" for v in GRID["cutoff"])
            + "} Hz, bracketing the band the derivative study (docs/derivative_study.md) "
            "finds stable (the raw difference diverges and is not a candidate)",
        ]
    )
    if chosen is None:
        verdict = "\nNo grid point is admissible: no setting is chosen.\n"
    else:
        verdict = (
            f"\n## Chosen setting\n\n**{_setting_text(chosen)}**, mismatch "
            f"{chosen['mismatch']:.3f} (F_N std over the last {STABILITY_TAIL:g} s "
            f"{chosen[STD]:.3f} N).\n\n"
            + _numbers_table(chosen)
            + "\nThe same friction and start pose at every cut-off of the grid:\n\n"
            + _across_cutoffs(rows, chosen)
            + _flank_text(rows, chosen)
            + "\nAs `--set` overrides:\n\n"
            + "\n".join(f"    --set '{o}'" for o in overrides(chosen))
            + "\n"
        )
    unconstrained = (
        "\n## The unconstrained best\n\n" + _difference_text(best, chosen)
        if best is not None and chosen is not None
        else ""
    )
    return (
        "# Calibration against chapter 3\n\n"
        "Generated by `contour calibrate` (diagrams/studies/calibration.py); regenerate "
        "rather than edit.\n\n"
        "## How it works\n\n"
        "The thesis does not give the joints' Coulomb friction, the start pose, or how the "
        "force-error derivative is taken (docs/model.md §15; with k_Df = 0.1 at 2 ms the raw "
        "difference diverges, so a low-pass cut-off must be chosen). They are settled here "
        f"once, jointly, by running `{SCENARIO}` (constant k_V = k_F = 1.5) at every point "
        "of a grid and comparing it with the chapter 3 numbers **only**; chapter 4 is then "
        "predicted with the chosen values and no further tuning. The cut-off is "
        "calibrated together with the rest because the two interact: which friction and "
        "start pose best reproduce the thesis's force band depends on the cut-off, and "
        "the cut-off's stable band depends on the friction and start pose. The grid "
        f"({len(rows)} runs):\n\n{grid_text}\n\n"
        "### Score\n\n"
        "Chapter 3's text gives four numbers: the normal force \"varies between 7.8 and "
        '12.9" N, and the y "error varies between −0.01 and 0.01 meters". Each run is '
        "measured over the metrics window, from "
        f"{SETTLE_AFTER_BOUNCING:g} s after the first-contact bouncing ends (the landing "
        f"that begins a contact of at least {SETTLED_CONTACT:g} s) to the end: F_N_min, "
        "F_N_max of F_N and tangential_error_min, _max of e = y_ref − y. The score is\n\n"
        "    mismatch = ((F_N_min − 7.8)/5.1)² + ((F_N_max − 12.9)/5.1)²\n"
        "             + ((tangential_error_min − (−0.01))/0.02)²\n"
        "             + ((tangential_error_max − 0.01)/0.02)²\n\n"
        "5.1 N and 0.02 m are the widths of the thesis's own two ranges, so each term is a "
        "squared deviation in units of the range it belongs to: force and position count "
        "on a common scale, each of the four numbers the text gives counts equally, and a "
        "term of 1 means that end is off by a whole thesis range. Lower is better; a run "
        "that diverges scores inf.\n\n"
        "### Admissibility (robustness requirement)\n\n"
        "A grid point is **admissible** only if (1) its run is *stable*, (2) its torques "
        'are *smooth*, as chapter 3 says they are ("the control torques are smooth"; '
        "diagrams/metrics.py `torque_smoothness`: after the first-contact transient each "
        f"joint's Γ of τ, eq. 4.1, grows by less than {SMOOTH_GROWTH:.0%} of what it grew "
        "up to it), and (3) the runs at both neighbouring cut-offs on the grid, with the "
        "same friction and start pose, are stable too. The end cut-offs "
        f"{GRID['cutoff'][0]:g} and {GRID['cutoff'][-1]:g} Hz have one neighbour only "
        "and are never admissible. *Stable* is the derivative study's criterion, one "
        "shared function (diagrams/metrics.py `stability`): the run does not diverge, "
        "touches the wall and, after the first-contact transient, never leaves it "
        "(F_N > 0 throughout the metrics window), and F_N's standard deviation over the "
        f"last {STABILITY_TAIL:g} s is below {STABLE_FORCE_STD:g} N (a settled force loop, "
        "not a limit cycle). The chosen setting is the admissible point with the lowest "
        "mismatch.\n\n"
        "Why: the thesis's force band (7.8-12.9 N) is 5.1 N wide. Near its stability "
        "boundary the force loop is barely damped, and the first-contact oscillation "
        "rings on into the metrics window, widening the band; well inside the stable "
        "band the loop settles and the band is narrow. "
        + _band_width_text(rows)
        + " A score that rewards a wide band therefore rewards closeness to "
        "instability, and its unconstrained minimum drifts onto the boundary. A setting "
        "there is not a robust property of the model: one grid step of the cut-off tips "
        "it into losing the wall or into a limit cycle, chapter 4 (the same loop with "
        "k_F moving) may fall on the wrong side. Requiring stability one grid step either "
        "side keeps the chosen point inside the stable band (the derivative study, run at "
        "the chosen values, shows the whole band). Points whose band is wide because the "
        "torques chatter at the sampling rate are refused by (2): chapter 3's torques are "
        "smooth.\n\n"
        f"## The {min(TOP, len(admissible))} best admissible settings\n\n"
        + _table(ranked(admissible)[:TOP])
        + "\nThe best admissible setting at each start pose and elbow sign:\n\n"
        + _best_per_pose(rows)
        + verdict
        + unconstrained
        + "\n## What no setting matches\n\n"
        "Computed from the rows: a thesis number outside our range over the admissible "
        "points cannot be matched by the calibration.\n\n"
        + _reach_text(rows)
        + "\n## Stability over the grid\n\n"
        + _stability_text(rows)
        + f"\nThe {len(rows)} runs took {sum(r[RUN_TIME] for r in rows):.0f} s of worker "
        f"time in all (this call: {wall_time:.0f} s of wall time on {workers} worker "
        "processes, running what the table lacked). Every row is in calibration.json; "
        "calibration.png shows the "
        "mismatch over Fc1 × Fc2 at the chosen start pose and cut-off (left) and, at that "
        "pose, each cell's lowest mismatch over the cut-offs (right), inadmissible cells "
        "hatched grey.\n"
    )


def main(out_dir: str | None = None, **options) -> int:
    from contour_tracking.diagrams.metrics import STABILITY_TAIL, STABLE_FORCE_STD
    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text

    out = Path(out_dir or "out")
    workers = options.get("workers", 2)
    start = time.perf_counter()
    rows = run_study(out / "calibration", **options)
    wall_time = time.perf_counter() - start
    markdown, json_file, figure = (out / f"calibration.{ext}" for ext in ("md", "json", "png"))
    with after_the_runs(
        out / "calibration" / RESULTS, len(rows), [markdown, json_file, figure]
    ) as kept:
        chosen = choose_admissible(rows)
        best = choose(rows)
        text = _markdown(rows, chosen, wall_time, workers)
        record = {
            "scenario": SCENARIO,
            "grid": {
                k: [list(v) if isinstance(v, tuple) else v for v in vs] for k, vs in GRID.items()
            },
            "thesis": THESIS,
            "scale": SCALE,
            "score": f"sum over {', '.join(QUANTITIES)} of ((ours - thesis)/scale)^2 over "
            "the metrics window; null = inf (diverged or no contact)",
            "stability": f"not diverged, contact kept after the first-contact transient "
            f"(never touching counts as lost), F_N std over the last {STABILITY_TAIL:g} s "
            f"< {STABLE_FORCE_STD:g} N (diagrams.metrics.stability)",
            "admissibility": "stable, smooth torques (diagrams.metrics.torque_smoothness), and "
            "stable at both neighbouring grid cut-offs with the same friction and start pose; "
            "the end cut-offs are never admissible",
            "chosen": _plain(chosen),
            "overrides": overrides(chosen) if chosen else None,
            "unconstrained_best": _plain(best),
            "unconstrained_best_overrides": overrides(best) if best else None,
            "stability_counts": stability_counts(rows),
            "band_widths": band_widths(rows),
            "reach_all": _plain(reach(rows)),
            "reach_admissible": _plain(reach([r for r in rows if r["admissible"]])),
            "wall_time": wall_time,
            "workers": workers,
            "rows": _plain(rows),
        }
        kept.done(atomic_write_text(markdown, text))
        kept.done(atomic_write_text(json_file, json.dumps(record, indent=2) + "\n"))
        kept.done(atomic_write(figure, lambda tmp: _figure(rows, chosen, tmp)))
    print(text)
    print(f"{len(rows)} runs in {wall_time:.1f} s wall time on {workers} workers; wrote {out}/")
    return 0
