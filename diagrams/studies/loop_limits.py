"""`contour study-loop-limits OUT`: docs/sweep_loop_limits.md from the loop-limits sweep.

OUT is the folder `contour sweep sweeps/loop_limits.yaml` wrote (its results.csv and
sweep.yaml). For each controller on each contour the note gives the first setting of
each loop axis (the others ideal) at which the run loses contact, diverges or doubles
its RMS force error against the ideal loop; the delay × bandwidth plane; and the checks:

- the delay margin of the normal force loop (docs/model.md §21): the loop linearised in
  contact, L(s) = (C_F(s)·(k + k_b·s) + C_x(s))·e^{−sτ}·A(s) / (Λ·s² + k_b·s + k), with Λ
  the arm's effective mass along the contour's normal at first contact, k, k_b the
  wall's spring and damper (eq. 3.2.15-3.2.17), C_F the controller's gain on the measured
  force and C_x its gain on the tip's normal position (docs/model.md §8, §12), τ = (d +
  ½)·T (the computation delay and the zero-order hold's half sample), A(s) = 1/(1 +
  s/2πf_c) the actuator (eq. 21.2). At each gain crossover ω_c the phase margin φ_m
  leaves a delay margin φ_m/ω_c; the loop is predicted unstable where a margin is < 0;
- the encoders' force ripple: a quantisation step Δq = 2π/N of either joint moves the
  measured normal position by |n·J_i|·Δq/2 at most, which the controller's normal
  stiffness C_x(0) turns into a force step, of which the series spring passes
  k/(k + C_x(0)).
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.outputs import atomic_write_text
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.benchmark import known_controllers
from contour_tracking.diagrams.studies.results_table import RESULTS, decoded, read_results
from contour_tracking.diagrams.studies.sweep import (
    SWEEP_COPY,
    points,
    sweep_from_yaml,
    sweep_variants,
    value_text,
)
from contour_tracking.diagrams.typed_yaml import read_text
from contour_tracking.systems.admittance_controller import AdmittanceControllerParameters
from contour_tracking.systems.analytic_arm import mass_matrix
from contour_tracking.systems.hybrid_controller import (
    HybridControllerParameters,
    LowPassDerivative,
)
from contour_tracking.systems.impedance_controller import ImpedanceControllerParameters
from contour_tracking.systems.kinematics import inverse_kinematics, tool_tip_jacobian
from contour_tracking.systems.parallel_controller import ParallelControllerParameters

DOC = Path("docs/sweep_loop_limits.md")
FORCE_ERROR = "force_error_rms [N]"
DELAY, BANDWIDTH, COUNTS = "loop.delay_samples", "loop.actuator_bandwidth", "loop.encoder_counts"
AXES = (DELAY, BANDWIDTH, COUNTS)
DOUBLED = 2.0  # a force error this many times the ideal loop's is a break
# The hybrid law's feedback gains (docs/model.md §8.2), normal force and tangential loops.
HYBRID_GAINS = {"normal": ("k_Pf", "k_Df"), "tangential": ("k_Pv", "k_Iv", "k_Dv")}


class LoopLimitsError(ScenarioError):
    """A folder that holds no loop-limits sweep: one line."""


# ---------------------------------------------------------------------------------------
# The linear normal loop


def contact_pose(scenario):
    """(q1, q2, n): the joint angles where the start's tip meets the contour along its
    normal, and the outward normal there."""
    x, y = scenario.start.tip
    frame = scenario.wall.geometry().frame(x, y)
    n = frame.normal
    cx, cy = x + frame.penetration * n[0], y + frame.penetration * n[1]
    arm = scenario.arm
    q1, q2 = inverse_kinematics(cx, cy, arm.l1, arm.l2, scenario.start.elbow_sign)
    return q1, q2, n


def _contact_jacobian_and_mass(scenario):
    q1, q2, n = contact_pose(scenario)
    J = np.array(tool_tip_jacobian(q1, q2, scenario.arm.l1, scenario.arm.l2))
    return J, np.array(mass_matrix(scenario.arm, q2)), np.asarray(n)


def normal_row(scenario) -> np.ndarray:
    """n·J_M at first contact [m/rad]: the normal position each joint's radian moves."""
    J, _, n = _contact_jacobian_and_mass(scenario)
    return n @ J


def effective_masses(scenario) -> tuple[float, float]:
    """(Λ_n, Λ_t) [kg] at first contact: along the normal, 1/(n·J·M⁻¹·Jᵀ·n); along the
    tangent with the wall holding the normal, t·Λ·t, Λ = (J·M⁻¹·Jᵀ)⁻¹."""
    J, M, n = _contact_jacobian_and_mass(scenario)
    inverse = J @ np.linalg.solve(M, J.T)  # Λ⁻¹
    t = np.array([-n[1], n[0]])
    return float(1.0 / (n @ inverse @ n)), float(t @ np.linalg.inv(inverse) @ t)


def _derivative(controller):
    """The hybrid law's filtered difference as s·ω_f/(s + ω_f) (or s, raw; docs/model.md §8.2)."""
    d = controller.derivative
    wf = 2 * math.pi * d.cutoff if isinstance(d, LowPassDerivative) else 0.0
    return lambda s: s * wf / (s + wf) if wf else s


def controller_gains(controller):
    """(C_F, C_x, C_t): functions of s, the controller's normal command per unit force
    error and per unit normal position error, and its tangential command per unit
    tangential position error (docs/model.md §8.2, §12); None for a law this module
    does not model."""
    c = controller
    if isinstance(c, HybridControllerParameters):
        D = _derivative(c)
        return (
            lambda s: c.k_Pf + c.k_If / s + c.k_Df * D(s),
            lambda s: 0.0,
            lambda s: c.k_Pv * s + c.k_Iv + c.k_Dv * s * D(s),
        )
    if isinstance(c, ImpedanceControllerParameters):
        return (
            lambda s: 0.0,
            lambda s: c.stiffness_normal + c.damping_normal * s,
            lambda s: c.stiffness_tangent + c.damping_tangent * s,
        )
    if isinstance(c, AdmittanceControllerParameters):
        return (
            lambda s: c.stiffness * (c.force_proportional + c.force_integral / s),
            lambda s: c.stiffness + c.damping * s,
            lambda s: c.stiffness + c.damping * s,
        )
    if isinstance(c, ParallelControllerParameters):
        return (
            lambda s: c.force_proportional + c.force_integral / s,
            lambda s: c.stiffness_normal + c.damping * s,
            lambda s: c.stiffness_tangent + c.damping * s,
        )
    return None


LOOPS = ("normal", "tangential")


def open_loop(scenario, loop: str):
    """L(s) without delay or actuator: the normal force loop against the wall, or the
    tangential motion loop of the mass Λ_t (the module's docstring)."""
    gains = controller_gains(scenario.controller)
    if gains is None:
        return None
    C_F, C_x, C_t = gains
    k, kb = scenario.wall.k_wall, scenario.wall.k_b_wall
    normal_mass, tangent_mass = effective_masses(scenario)
    if loop == "normal":
        return lambda s: (C_F(s) * (k + kb * s) + C_x(s)) / (normal_mass * s * s + kb * s + k)
    return lambda s: C_t(s) / (tangent_mass * s * s)


def loop_margins(
    scenario, delay_samples: int, bandwidth: float, loop: str
) -> list[tuple[float, float]]:
    """(ω_c [rad/s], φ_m [rad]) at each gain crossover of L(jω)·e^{−jωτ}·A(jω) below the
    Nyquist frequency, τ = (d + ½)·T and A the actuator's lag (none at f_c = 0)."""
    L = open_loop(scenario, loop)
    if L is None:
        return []
    T = scenario.controller.period
    tau = (delay_samples + 0.5) * T

    w = np.logspace(-1, math.log10(math.pi / T), 20000)
    s = 1j * w
    actuator = 1.0 / (1.0 + s / (2 * math.pi * bandwidth)) if bandwidth else 1.0
    values = L(s) * np.exp(-s * tau) * actuator
    magnitude, phase = np.abs(values), np.unwrap(np.angle(values))
    out = []
    for i in np.flatnonzero((magnitude[:-1] >= 1.0) & (magnitude[1:] < 1.0)):
        share = (magnitude[i] - 1.0) / (magnitude[i] - magnitude[i + 1])
        wc = float(w[i] + (w[i + 1] - w[i]) * share)
        out.append((wc, float(math.pi + phase[i] + (phase[i + 1] - phase[i]) * share)))
    return out


def delay_margin(scenario, loop: str) -> tuple[float, float, float] | None:
    """(ω_c [rad/s], φ_m [deg], delay margin φ_m/ω_c in samples) of the ideal loop at its
    crossover with the smallest margin; None without a crossover or a model."""
    margins = loop_margins(scenario, 0, 0.0, loop)
    if not margins:
        return None
    wc, pm = min(margins, key=lambda m: m[1] / m[0])
    return wc, math.degrees(pm), pm / wc / scenario.controller.period


def predicted_unstable(scenario, delay_samples: int, bandwidth: float, loops=LOOPS) -> str | None:
    """The first of `loops` with a phase margin ≤ 0 at d, f_c; None when all hold."""
    for loop in loops:
        if any(pm <= 0 for _, pm in loop_margins(scenario, delay_samples, bandwidth, loop)):
            return loop
    return None


def encoder_force_step(scenario, counts: int) -> float | None:
    """The largest normal-force step [N] one count of quantisation commands through the
    controller's normal stiffness (the module's docstring); None without a stiffness."""
    gains = controller_gains(scenario.controller)
    if gains is None:
        return None
    stiffness = abs(gains[1](0.0))
    if stiffness == 0.0:
        return 0.0
    k = scenario.wall.k_wall
    step = float(np.sum(np.abs(normal_row(scenario)))) * math.pi / counts  # Δq/2 per joint
    return stiffness * step * k / (k + stiffness)


# ---------------------------------------------------------------------------------------
# The note


def _read(out: Path):
    sweep_file, table = out / SWEEP_COPY, out / RESULTS
    for path in (sweep_file, table):
        if not path.is_file():
            raise LoopLimitsError(
                f"{path} does not exist; run `contour sweep sweeps/loop_limits.yaml` first"
            )
    sweep = sweep_from_yaml(read_text(sweep_file), source=str(sweep_file))
    missing = [axis for axis in AXES if axis not in sweep.grid]
    if missing:
        raise LoopLimitsError(f"{sweep_file}: grid: no {', '.join(missing)}; not a loop sweep")
    head, rows, _ = read_results(table, warn=False)
    labels = ["variant", *sweep.grid]
    planned = {
        (variant, *(value_text(point[a]) for a in sweep.grid))
        for point in points(sweep)
        for variant in sweep_variants(sweep)
    }
    rows = (decoded(row, labels) for row in rows if head)
    by_point = {key: row for row in rows if (key := tuple(row[n] for n in labels)) in planned}
    return sweep, by_point


def _label(axis: str, value: float) -> str:
    if axis == DELAY:
        return f"d = {value_text(value)}"
    if axis == BANDWIDTH:
        return "f_c ideal" if value == 0 else f"f_c = {value_text(value)} Hz"
    if value == 0:
        return "N exact"
    exponent = math.log2(value)
    return f"N = 2^{exponent:.0f}" if exponent.is_integer() else f"N = {value_text(value)}"


def _judge(row, baseline) -> str:
    """ok, doubled, or the run's status (lost_contact, diverged, ...); `missing`."""
    if row is None:
        return "missing"
    if row["status"] != "ok":
        return row["status"]
    base = baseline[FORCE_ERROR] if baseline and baseline["status"] == "ok" else None
    error = row[FORCE_ERROR]
    if base is not None and error is not None and error >= DOUBLED * base:
        return "doubled"
    return "ok"


def _error(row) -> str:
    return "—" if row is None or row.get(FORCE_ERROR) in (None, "") else f"{row[FORCE_ERROR]:.3g}"


def note(sweep, by_point: dict, source: str) -> str:
    """docs/sweep_loop_limits.md's text from the sweep and its rows."""
    grid = sweep.grid
    ideal = {axis: grid[axis][0] for axis in grid}
    variants = sweep_variants(sweep)

    def row_at(variant, **values):
        point = {**ideal, **values}
        return by_point.get((variant, *(value_text(point[a]) for a in grid)))

    scenarios = {
        v: load_scenario(sweep.scenario, [*sweep.common, *o]) for v, o in variants.items()
    }
    runs = sum(1 for _ in by_point)
    lines = [
        "# Where each controller breaks in a real loop",
        "",
        f"Generated by `contour study-loop-limits {source}` (diagrams/studies/loop_limits.py) "
        f"from `contour sweep sweeps/loop_limits.yaml` ({runs} rows). Every built-in "
        "controller at its tuned gains (diagrams/controllers.yaml) on the thesis line and "
        "the convex disc, runs of "
        f"{load_scenario(sweep.scenario, sweep.common).duration:g} s, through the loop of "
        "docs/model.md §21: computation delay d samples (T = 2 ms), actuator bandwidth f_c "
        "(eq. 21.2, after the clamp), encoder counts N per revolution (eq. 21.3); the joint "
        "velocity stays exact. Regenerate with",
        "",
        "    .venv/bin/contour sweep sweeps/loop_limits.yaml   # → out/loop_limits/",
        f"    .venv/bin/contour study-loop-limits {source}",
        "    cp out/loop_limits/sweep.png docs/sweep_loop_limits.png",
        "",
        "![RMS force error against the delay, one panel per actuator bandwidth and "
        "encoder setting; × marks a run that lost contact](sweep_loop_limits.png)",
        "",
        "**The reduction.** The full grid is 4 × 4 × 4 = 64 points per controller and "
        "contour (512 runs); the 200 Hz actuator makes the integrator take steps of "
        "~1/(2π·200 Hz) and those runs cost 5-10× an ideal one. The sweep runs the "
        "delay × bandwidth plane whole (16 points) and the encoder axis alone (3 more), "
        "19 points, 152 runs (`slices` in the sweep file). Each axis alone is in it (a row "
        "or column of the plane, or the encoder axis), so every first break along an axis "
        "is found; what is not run is encoders combined with a delay or a lag.",
        "",
        f"A break is the first setting, the other axes ideal, at which the run loses "
        f"contact (lift-offs after the first-contact bouncing), diverges, or has an RMS "
        f"force error ≥ {DOUBLED:g}× its ideal-loop run's (`doubled`).",
        "",
        "## First breaks",
        "",
        "| controller | contour | ideal F error RMS [N] | delay | actuator | encoders |",
        "|---|---|---|---|---|---|",
    ]
    breaks = {}
    for variant in variants:
        controller, _, contour = variant.partition("-")
        base = row_at(variant)
        cells = []
        for axis in AXES:
            found = None
            for value in grid[axis][1:]:
                row = row_at(variant, **{axis: value})
                kind = _judge(row, base)
                if kind != "ok":
                    found = (value, kind, row)
                    break
            breaks[variant, axis] = found
            if found is None:
                cells.append("none")
            else:
                error = _error(found[2])
                shown = "" if error == "—" else f" ({error} N)"
                cells.append(f"{_label(axis, found[0])}: {found[1]}{shown}")
        lines.append(f"| {controller} | {contour} | {_error(base)} | " + " | ".join(cells) + " |")

    lines += [
        "",
        "## The checks",
        "",
        "**Delay and actuator: the loops' margins.** Each controller's law linearised in "
        "contact (diagrams/studies/loop_limits.py), two loops: the normal force loop "
        "L_n(s) = (C_F(s)·(k + k_b·s) + C_x(s)) / (Λ_n·s² + k_b·s + k), with k = 1e5 N/m, "
        "k_b = 200 N·s/m (eq. 3.2.15-3.2.17), C_F the law's gain on the measured force "
        "error and C_x on the normal position (docs/model.md §8.2, §12); and the tangential "
        "motion loop L_t(s) = C_t(s)/(Λ_t·s²), the wall holding the normal. Λ_n = "
        "1/(n·J·M⁻¹·Jᵀ·n) and Λ_t = t·(J·M⁻¹·Jᵀ)⁻¹·t at first contact. Each is multiplied "
        "by e^{−sτ}, τ = (d + ½)·T (the hold's half sample), and by the actuator's "
        "1/(1 + s/2πf_c). The delay margin is φ_m/ω_c at the crossover ω_c of the ideal "
        "loop; the predicted break is the first d, or f_c, at which a loop's phase margin "
        "is ≤ 0. Joint friction and the wall's one-way damper are left out.",
        "",
        "| controller | contour | Λ_n, Λ_t [kg] | normal: ω_c [rad/s], φ_m [°], margin "
        "[samples] | tangential: ω_c, φ_m, margin | predicted first d (loop) | measured "
        "first d | predicted first f_c | measured first f_c |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    agree = total = 0
    for variant, scenario in scenarios.items():
        controller, _, contour = variant.partition("-")
        if controller_gains(scenario.controller) is None:
            continue
        masses = effective_masses(scenario)
        margins = []
        for loop in LOOPS:
            m = delay_margin(scenario, loop)
            margins.append("—" if m is None else f"{m[0]:.0f}, {m[1]:.0f}, {m[2]:.2f}")
        first_d = next(
            (
                (d, why)
                for d in grid[DELAY][1:]
                if (why := predicted_unstable(scenario, int(d), 0.0))
            ),
            None,
        )
        first_f = next(
            ((f, why) for f in grid[BANDWIDTH][1:] if (why := predicted_unstable(scenario, 0, f))),
            None,
        )

        def shown(found, axis):
            return "none" if found is None else f"{_label(axis, found[0])} ({found[1]})"

        lines.append(
            f"| {controller} | {contour} | {masses[0]:.1f}, {masses[1]:.2f} | {margins[0]} | "
            f"{margins[1]} | {shown(first_d, DELAY)} | {shown(breaks[variant, DELAY], DELAY)} | "
            f"{shown(first_f, BANDWIDTH)} | {shown(breaks[variant, BANDWIDTH], BANDWIDTH)} |"
        )
        for d in grid[DELAY]:
            for f in grid[BANDWIDTH]:
                row = row_at(variant, **{DELAY: d, BANDWIDTH: f})
                if row is None:
                    continue
                unstable = predicted_unstable(scenario, int(d), f) is not None
                agree += unstable == (row["status"] in ("lost_contact", "diverged"))
                total += 1
    lines += [
        "",
        f"Over the whole delay × bandwidth plane, the prediction \"a loop's phase margin "
        f'≤ 0" and the measurement "lost contact or diverged" agree at {agree} of {total} '
        "points (the disagreements are listed in the plane below: `!` marks a point the "
        "margins call unstable that kept contact, `?` one they call stable that did not).",
        "",
        "**Encoders: the force step of one count.** A count Δq = 2π/N of either joint moves "
        "the measured normal position by at most |n·J_i|·Δq/2; the law's normal stiffness "
        "C_x(0) (impedance K_n, admittance K_p, parallel K_pn; the hybrid law has none) "
        "turns it into a command step, of which the wall's spring in series passes "
        "k/(k + C_x(0)). The measured column is the rise of the RMS force error over the "
        "ideal loop's, √(e_N² − e_ideal²) (— where it fell).",
        "",
        "| controller | contour | "
        + " | ".join(
            f"{_label(COUNTS, n)}: predicted step / measured rise [N]" for n in grid[COUNTS][1:]
        )
        + " |",
        "|---|---|" + "---|" * (len(grid[COUNTS]) - 1),
    ]
    for variant, scenario in scenarios.items():
        controller, _, contour = variant.partition("-")
        base = row_at(variant)
        cells = []
        for n in grid[COUNTS][1:]:
            step = encoder_force_step(scenario, int(n))
            row = row_at(variant, **{COUNTS: n})
            rise = "—"
            if row is not None and row["status"] == "ok" and base and base["status"] == "ok":
                gap = row[FORCE_ERROR] ** 2 - base[FORCE_ERROR] ** 2
                rise = f"{math.sqrt(gap):.3g}" if gap > 0 else "—"
            elif row is not None:
                rise = row["status"]
            cells.append(f"{'—' if step is None else f'{step:.3g}'} / {rise}")
        lines.append(f"| {controller} | {contour} | " + " | ".join(cells) + " |")
    lines += ["", *fuzzy_section(sweep, breaks)]
    lines += [
        "## The delay × bandwidth plane",
        "",
        "Each cell: RMS force error [N] over the statistics window, or the status; "
        "`2×` marks a doubled error; `!`/`?` a disagreement with the margins' prediction.",
        "",
    ]
    for variant, scenario in scenarios.items():
        base = row_at(variant)
        lines += [
            f"### {variant}",
            "",
            "| d | " + " | ".join(_label(BANDWIDTH, f) for f in grid[BANDWIDTH]) + " |",
            "|---|" + "---|" * len(grid[BANDWIDTH]),
        ]
        for d in grid[DELAY]:
            cells = []
            for f in grid[BANDWIDTH]:
                row = row_at(variant, **{DELAY: d, BANDWIDTH: f})
                kind = _judge(row, base)
                cell = _error(row) if kind in ("ok", "doubled") else kind
                cell += " 2×" if kind == "doubled" else ""
                if row is not None and controller_gains(scenario.controller) is not None:
                    unstable = predicted_unstable(scenario, int(d), f) is not None
                    lost = row["status"] in ("lost_contact", "diverged")
                    cell += "" if unstable == lost else (" !" if unstable else " ?")
                cells.append(cell)
            lines.append(f"| {value_text(d)} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def largest_stable_scale(scenario, names: tuple[str, ...], loop: str, delay_samples: int) -> float:
    """The largest factor x by which the controller's gains `names` may be scaled
    together (the others as they are) with `loop` keeping a positive phase margin
    under `delay_samples` (bisection to 0.1 %)."""
    low, high = 0.0, 1.0

    def stable(x):
        gains = {name: x * getattr(scenario.controller, name) for name in names}
        changed = replace(scenario, controller=replace(scenario.controller, **gains))
        return predicted_unstable(changed, delay_samples, 0.0, (loop,)) is None

    while stable(high):
        low, high = high, 2 * high
    while high - low > 1e-3 * high:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if stable(middle) else (low, middle)
    return low


def fuzzy_section(sweep, breaks: dict) -> list[str]:
    """What the limits say about the fuzzy tuner: the hybrid law's margins at the tuned
    and at the thesis's gains, and the force gain a one-sample delay allows."""
    known = known_controllers()
    lines = ["## The fuzzy tuner under a realistic loop", ""]
    rows = []
    for name in ("hybrid", "hybrid_fuzzy"):
        scenario = load_scenario(sweep.scenario, [*sweep.common, *known[name]])
        cells = []
        for loop, names in HYBRID_GAINS.items():
            wc, pm, samples = delay_margin(scenario, loop)
            scale = largest_stable_scale(scenario, names, loop, 1)
            gains = ", ".join(f"{getattr(scenario.controller, n):.3g}" for n in names)
            cells.append(f"{gains} | {wc:.0f}, {pm:.0f}°, {samples:.2f} | {scale:.2f}")
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    hybrid_breaks = [
        f"{variant}: {_label(DELAY, found[0])} ({found[1]})"
        for (variant, axis), found in breaks.items()
        if axis == DELAY and variant.startswith("hybrid-") and found
    ]
    lines += [
        "| gains | k_Pf, k_Df | normal loop: ω_c [rad/s], φ_m, delay margin [samples] | "
        "largest scale of k_Pf, k_Df stable at d = 1 | k_Pv, k_Iv, k_Dv | tangential loop: "
        "ω_c, φ_m, margin | largest scale of k_Pv, k_Iv, k_Dv stable at d = 1 |",
        "|---|---|---|---|---|---|---|",
        *rows,
        "",
        "The tuned hybrid law (with the fuzzy tuner) breaks at "
        + ("; ".join(hybrid_breaks) or "no delay of the sweep")
        + ". Both its tuned gains and the thesis's (Table 3.2.2, `hybrid_fuzzy`) leave "
        "the normal force loop a delay margin below one 2 ms sample: the loop is pure "
        "force feedback on a 1e5 N/m wall with only the wall's damper, so its crossover "
        "sits above the contact resonance √(k(1 + k_Pf)/Λ_n) with the little phase the "
        "damper gives. The fuzzy tuner cannot move that margin: it adapts the feedforward "
        "gains k_V, k_F (eq. 4.2-4.3), which multiply the references (eq. 3.2.3-3.2.6), not "
        "the errors, so they are not in L(s); and its rule for a small error with big "
        "chattering (B) is a dead zone (ΔK = 0), none lowers a feedback gain. Under a "
        "computation delay of one sample, the realistic case at 500 Hz, the law needs its "
        "force gains and its velocity gains (whose loop on the light tangential mass Λ_t "
        "has a margin below one sample too) scaled down by the factors above, whatever "
        "the tuner does. In this model the tuner's advantage can be "
        "judged in a delayed loop only at force gains below that.",
        "",
    ]
    return lines


def main(out_dir: str, doc: str | None = None) -> int:
    """`contour study-loop-limits OUT`: writes docs/sweep_loop_limits.md (or `doc`)."""
    out = Path(out_dir)
    sweep, by_point = _read(out)
    path = Path(doc) if doc else DOC
    atomic_write_text(path, note(sweep, by_point, str(out)) + "\n")
    print(f"wrote {path}")
    return 0
