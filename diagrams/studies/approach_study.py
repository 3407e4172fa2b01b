"""First contact through the guarded approach (docs/model.md §18): `contour study-approach`.

Runs the two approach sweeps (sweeps/approach_line.yaml, sweeps/approach_disc.yaml)
through the sweep runner (diagrams/studies/sweep.py: OUT/approach_line/results.csv, ...)
and writes OUT/sweep_approach.md and OUT/sweep_approach.png (and OUT/first_contact.png,
the README's: F_N at first contact on the disc without and with the approach): for
the line and the disc, the impact peak against the passive-impact bound
v·(√(k·Λ) + k_b) (docs/model.md §18.3), its lift-offs and its settling time, against
the targets (at v ≤ 1 cm/s: peak ≤ 2·ref_n, no lift-off, settled within ±5 % in ≤ 0.5 s).

Λ = (nᵀ J_M M⁻¹ J_Mᵀ n)⁻¹ is the arm's effective mass along the wall's normal n at the
scenario's start pose, M from the plant (MultibodyPlant.CalcMassMatrix).
"""

import math
from pathlib import Path

import numpy as np
from pydrake.systems.framework import DiagramBuilder

from contour_tracking.diagrams.build import start_positions
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.runner import after_the_runs, simulate_scenarios
from contour_tracking.diagrams.studies.sweep import (
    SweepError,
    load_sweep,
    run_sweep,
    swept_fields,
)
from contour_tracking.diagrams.typed_yaml import read_text
from contour_tracking.systems.kinematics import tool_tip_jacobian, tool_tip_position
from contour_tracking.systems.scara_arm import AddScaraArm

SWEEPS = ("sweeps/approach_line.yaml", "sweeps/approach_disc.yaml")
SPEED = "approach.speed"
TARGET_SPEED = 0.01  # m/s: the targets hold at and below it
PEAK_LIMIT = 2.0  # × ref_n
SETTLING_LIMIT = 0.5  # s
MARKDOWN, FIGURE = "sweep_approach.md", "sweep_approach.png"
# The README's figure: F_N at first contact on the disc, without and with the approach.
FIRST_CONTACT = "first_contact.png"
FIRST_CONTACT_RUNS = (("circle_convex", "without"), ("circle_convex_guarded", "with"))


def effective_normal_mass(scenario) -> tuple[float, tuple[float, float]]:
    """Λ [kg] along the contour's normal at the start pose, and that normal."""
    builder = DiagramBuilder()
    plant = AddScaraArm(builder, params=scenario.arm)
    diagram = builder.Build()
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    q = start_positions(scenario)
    plant.SetPositions(context, np.array(q))
    M = plant.CalcMassMatrix(context)
    J = np.array(tool_tip_jacobian(*q, scenario.arm.l1, scenario.arm.l2))
    x, y = tool_tip_position(*q, scenario.arm.l1, scenario.arm.l2)
    n = np.array(scenario.wall.geometry().frame(x, y).normal, dtype=float)
    return float(1.0 / (n @ J @ np.linalg.solve(M, J.T) @ n)), (float(n[0]), float(n[1]))


def passive_peak_per_speed(scenario) -> float:
    """√(k·Λ) + k_b [N per m/s]: a passive impact's peak over its speed (docs/model.md §18.3)."""
    mass, _ = effective_normal_mass(scenario)
    return math.sqrt(scenario.wall.k_wall * mass) + scenario.wall.k_b_wall


def _value(row, name):
    value = row.get(name, "")
    return math.nan if value in ("", None) else float(value)


def _case(path: str, out: Path, options: dict) -> dict:
    sweep = load_sweep(path)
    if swept_fields(sweep) != [SPEED]:
        raise SweepError(f"{path}: grid: the approach study sweeps {SPEED} only")
    folder = out / Path(path).stem
    outcome = run_sweep(sweep, folder, copies={"sweep.yaml": read_text(path)}, **options)
    scenario = load_scenario(sweep.scenario, sweep.common)
    mass, normal = effective_normal_mass(scenario)
    return {
        "name": Path(path).stem,
        "scenario": Path(sweep.scenario).stem,
        "rows": outcome.rows,
        "table": outcome.path,
        "variants": list(sweep.variants),
        "mass": mass,
        "normal": normal,
        "per_speed": passive_peak_per_speed(scenario),
        "ref_n": scenario.references.normal_force,
    }


def _runs(case, variant):
    mine = [r for r in case["rows"] if r["variant"] == variant]
    return sorted(mine, key=lambda r: float(r[SPEED]))


def _meets(case, row) -> bool:
    settling = _value(row, "settling_time [s]")
    return (
        row["status"] == "ok"
        and _value(row, "impact_peak [N]") <= PEAK_LIMIT * case["ref_n"]
        and int(_value(row, "lift_offs")) == 0
        and settling <= SETTLING_LIMIT
    )


def _table(case) -> str:
    lines = [
        "| controller | v [mm/s] | peak [N] | bound [N] | peak / bound | lift-offs | "
        "settling [s] | v_n at contact [mm/s] | target |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---|",
    ]
    for variant in case["variants"]:
        for row in _runs(case, variant):
            v = float(row[SPEED])
            peak, bound = _value(row, "impact_peak [N]"), v * case["per_speed"]
            settling = _value(row, "settling_time [s]")
            target = ("met" if _meets(case, row) else "**missed**") if v <= TARGET_SPEED else ""
            lines.append(
                f"| {variant} | {v * 1e3:g} | {peak:.1f} | {bound:.1f} | {peak / bound:.2f} | "
                f"{int(_value(row, 'lift_offs'))} | "
                f"{'never' if math.isnan(settling) else f'{settling:.3f}'} | "
                f"{_value(row, 'contact_normal_speed [m/s]') * 1e3:.1f} | {target} |"
            )
    return "\n".join(lines)


def _figure(cases, path):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(11, 7.5), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.subplots(3, len(cases), squeeze=False, sharex=True)
    for column, case in enumerate(cases):
        peak_ax, lift_ax, settle_ax = axes[:, column]
        speeds = sorted({float(r[SPEED]) for r in case["rows"]})
        v = np.geomspace(speeds[0], speeds[-1], 50)
        peak_ax.plot(v * 1e3, v * case["per_speed"], "k--", label="passive bound v·(√(kΛ)+k_b)")
        peak_ax.axhline(PEAK_LIMIT * case["ref_n"], color="r", lw=0.8, label="2·ref_n")
        settle_ax.axhline(SETTLING_LIMIT, color="r", lw=0.8, label="0.5 s")
        for i, variant in enumerate(case["variants"]):
            runs = _runs(case, variant)
            x = [float(r[SPEED]) * 1e3 for r in runs]
            style = {"color": f"C{i}", "marker": "o", "ms": 4, "label": variant}
            peak_ax.plot(x, [_value(r, "impact_peak [N]") for r in runs], **style)
            lift_ax.plot(x, [_value(r, "lift_offs") for r in runs], **style)
            settle_ax.plot(x, [_value(r, "settling_time [s]") for r in runs], **style)
        peak_ax.set_title(
            f"{case['scenario']}: Λ = {case['mass']:.1f} kg, "
            f"bound {case['per_speed']:.0f} N per m/s",
            fontsize=9,
        )
        peak_ax.set_yscale("log")
        peak_ax.set_ylabel("impact peak [N]")
        lift_ax.set_ylabel("lift-offs")
        settle_ax.set_ylabel("settling ±5 % [s] (gap: never)")
        settle_ax.set_xlabel("approach speed v [mm/s]")
        for ax in axes[:, column]:
            ax.set_xscale("log")
            ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    axes[2, 0].legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, format="png")


def _first_contact_figure(path, window: float = 0.6):
    """F_N from first contact over `window` [s], the runs of FIRST_CONTACT_RUNS."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    results = simulate_scenarios([(name, ["duration=3"]) for name, _ in FIRST_CONTACT_RUNS])
    figure = Figure(figsize=(7, 3.4), dpi=100)
    FigureCanvasAgg(figure)
    ax = figure.subplots()
    for (name, label), result in zip(FIRST_CONTACT_RUNS, results, strict=True):
        t, F_N = result.logs["t"], result.logs["F_N"]
        t0 = t[np.flatnonzero(F_N > 0.0)[0]]
        shown = (t >= t0 - 0.05) & (t <= t0 + window)
        ax.plot((t[shown] - t0) * 1e3, F_N[shown], label=f"{label} the approach ({name})")
    ax.axhline(10.0, color="k", lw=0.6, ls=":", label="ref_n")
    ax.set_xlabel("time from first contact [ms]")
    ax.set_ylabel("F_N [N]")
    ax.set_title("First contact on the disc, hybrid controller (chapter 3 gains)", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(path, format="png")


# What limits the missed targets, measured on thesis_line_guarded at 5 mm/s unless said.
FINDING = """## What limits the missed targets

- **Impact peak.** Every controller stays within 0.8-1.4 × the passive bound from 5 mm/s
  up (the approach law's damping b_a acts through the first compression); below it the
  peak is the force reference's overshoot, not the impact. Before the approach law's
  speed reference faded with the handover ((1 − w)·v, docs/model.md §18.1) its term
  b_a·v pushed 20 N more at 1 cm/s once the wall stopped the tool: the disc's peak
  was 19.8 N, now 17.4 N.
- **hybrid settling: the law's k_If = 0.** Table 3.2.2's force law is P with
  feedforward, k_Pf·e_F + k_F·ref_n, so at rest F_N = (k_Pf + k_F)/(1 + k_Pf)·ref_n less
  what the joints' Coulomb friction holds: 11.67 N without friction (measured 11.78 N
  peak, never within ±5 %), 9.1 N drifting to 8.8 N with it. No handover setting
  changes a steady state; with k_If = 20 1/s (`hybrid_kIf20`) it settles in
  0.17-0.42 s.
- **parallel settling: its force integral k_IF = 5 1/s against the joints' friction.**
  Without friction it settles in 0.07 s; with it the integral's time constant
  (1 + k_PF)/k_IF = 0.3 s gives 0.8-0.9 s; ramp_time 0.05/0.1/0.2/0.4 s gives
  0.77/0.80/0.84/0.93 s. With k_IF = 20 1/s (`parallel_kIF20`) 0.21-0.35 s.
- **admittance and impedance lift-offs at 2 mm/s (admittance also at 5 mm/s on the
  line).** The impact is small (2.9-3.1 N); during the handover the tool rebounds
  (v_n turns positive at w ≈ 0.2, F_N falls from 2.9 N to 0 at w ≈ 0.38): the
  controllers' own push w·f_c, from a reference point on the contour, is below the
  wall's force. ramp_time 0.05, 0.2 or 0.6 s keeps the lift-off; the switch back to
  the approach (loss_time) brings the tool back. Neither settles within 0.5 s
  (no force integral in the impedance law; the admittance's outer loop 1.1-2.8 s).
"""


def _markdown(cases) -> str:
    parts = [
        "# First contact through the guarded approach\n",
        "Generated by `contour study-approach` (diagrams/studies/approach_study.py) from "
        f"{' and '.join(f'`{s}`' for s in SWEEPS)}: the approach speed v against every "
        "built-in controller (docs/model.md §18), each run 8 s from rest 5 mm off the "
        "wall. `hybrid` is thesis table 3.2.2's (k_If = 0), `hybrid_kIf20` the same with "
        "a force integral k_If = 20 1/s; `parallel_kIF20` the parallel controller with "
        "k_IF = 20 1/s instead of 5. The bound is a passive impact's peak, "
        "v·(√(k·Λ) + k_b), Λ = (nᵀ J_M M⁻¹ J_Mᵀ n)⁻¹ the arm's effective mass along the "
        "wall's normal at the start pose (M from the plant). Targets (issue 27), at "
        f"v ≤ {TARGET_SPEED * 1e3:g} mm/s: peak ≤ {PEAK_LIMIT:g}·ref_n, no lift-off, F_N "
        f"within ±5 % of ref_n for 0.2 s within {SETTLING_LIMIT:g} s of first contact.\n",
        f"![Impact peak against the passive bound, lift-offs and settling]({FIGURE})\n",
    ]
    for case in cases:
        parts.append(
            f"## {case['scenario']}\n\nΛ = {case['mass']:.2f} kg along n = "
            f"({case['normal'][0]:.3f}, {case['normal'][1]:.3f}); bound "
            f"{case['per_speed']:.0f} N per m/s.\n\n{_table(case)}\n"
        )
    parts.append(FINDING)
    return "\n".join(parts)


def main(sweeps=None, out_dir: str | None = None, **options) -> int:
    """`contour study-approach`: both sweeps (default SWEEPS), then OUT/sweep_approach.md
    and .png."""
    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text

    out = Path(out_dir or "out")
    cases = [_case(path, out, options) for path in sweeps or SWEEPS]
    markdown, figure, first = out / MARKDOWN, out / FIGURE, out / FIRST_CONTACT
    rows = sum(len(c["rows"]) for c in cases)
    with after_the_runs(cases[-1]["table"], rows, [markdown, figure, first]) as kept:
        text = _markdown(cases)
        kept.done(atomic_write_text(markdown, text))
        kept.done(atomic_write(figure, lambda tmp: _figure(cases, tmp)))
        kept.done(atomic_write(first, lambda tmp: _first_contact_figure(tmp)))
    print(text)
    print(f"  wrote {markdown}, {figure}, {first}")
    return 0
