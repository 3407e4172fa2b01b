"""Stability maps: the linearised loop's verdict (diagrams/stability.py) beside the
simulated one (diagrams.metrics.stability) at the same grid points, through the runner.

`contour stability-map SCENARIO --vary FIELD=V1,V2,... [--vary FIELD2=...]` makes one
runner Job per grid point; the worker simulates the scenario (the verdict of the
derivative study) and linearises it at rest at `at` (the operating point's first guess
from the same scenario with `start` overrides, e.g. controller.k_Df=0, whose static
equilibrium is the same and which settles; where that finds no rest point and `zero`
names states, a second guess: the scenario's own state with those set to 0).
A map named NAME writes OUT/NAME/results.csv (the rows), OUT/NAME.md (its section: the
agreement counts, the grid) and OUT/NAME.png; `contour stability-adaptation` writes
OUT/stability_adaptation.md. Either rebuilds OUT/stability.md from every section in OUT.
"""

from pathlib import Path

import numpy as np

from contour_tracking.diagrams.metrics import STABILITY_ROW
from contour_tracking.diagrams.studies.results_table import RESULTS
from contour_tracking.diagrams.studies.runner import (
    SIMULATION_ROW,
    after_the_runs,
    job,
    judged_row,
    run_jobs,
)

PREDICTED = (
    "at [s]",
    "predicted",
    "spectral_radius",
    "fd_error",
    "dominant_re",
    "dominant [Hz]",
    "dominant_states",
    "flip_abs",
    "why_not",
)
COLUMNS = (*SIMULATION_ROW, *(c.name for c in STABILITY_ROW), *PREDICTED)


FRICTION_TEXT = {
    "slip": "linearised sliding (Coulomb slope 0: the cruise's, and that of an "
    "oscillation much larger than the friction's velocity scale)",
    "stick": "linearised at the operating speed (its tanh's slope there; at rest the "
    "stiff stick slope)",
}


class MapError(ValueError):
    """A --vary that cannot be used: one line naming it."""


def _verdict(row) -> str:
    """The simulated verdict of a row."""
    return "stable" if row["stable"] else "unstable"


def parse_vary(text: str) -> tuple[str, list[float]]:
    """FIELD=V1,V2,... → (field, values)."""
    field, sep, values = text.partition("=")
    try:
        numbers = [float(v) for v in values.split(",")] if sep and values else []
    except ValueError:
        numbers = []
    if not field or not numbers:
        raise MapError(
            f"--vary {text}: expected FIELD=V1,V2,... with numbers, e.g. "
            "controller.derivative.cutoff=1,2,5"
        )
    return field, numbers


def map_row(scenario, start, at: float, friction: str = "slip", zero=(), at_s=None) -> dict:
    """One grid point, in the worker: the simulated verdict and the predicted one; with
    `at_s` [m] the operating point slides: the first sample at which the simulated
    tip's arc length reaches at_s, judged by its frozen-time Jacobian."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.metrics import compute_metrics
    from contour_tracking.diagrams.stability import analyse

    result = simulate(scenario)
    row = judged_row(
        result,
        compute_metrics(
            result.logs,
            diverged=result.diverged is not None,
            torque_limits=result.torque_limits,
        ),
    )
    if at_s is not None:
        reached = np.flatnonzero(result.logs["s"] >= at_s)
        if not reached.size:
            return {
                **row,
                **dict.fromkeys(PREDICTED),
                "predicted": "undetermined",
                "why_not": f"the tip never reaches s = {at_s:g} m",
            }
        at = float(result.logs["t"][reached[0]])
    analysis = analyse(scenario, at, start=start, friction=friction, frozen_time=at_s is not None)
    first = ""
    if analysis.problems and zero:  # the second guess: the own state, `zero` set to 0
        first = f"from the start run: {'; '.join(analysis.problems)} | from the own state "
        first += f"with {', '.join(zero)} = 0: "
        analysis = analyse(scenario, at, friction=friction, zero=tuple(zero))
    dominant = analysis.modes[0] if analysis.modes else None
    flips = [abs(m.z) for m in analysis.modes if m.z.real < 0.0 and m.z.imag == 0.0]
    return {
        **row,
        "at [s]": analysis.time,
        "predicted": analysis.verdict,
        "spectral_radius": analysis.spectral_radius,
        "fd_error": None if dominant is None else dominant.error,
        "dominant_re": None if dominant is None else dominant.z.real,
        "dominant [Hz]": None if dominant is None else dominant.frequency,
        "dominant_states": " ".join(c["state"] for c in analysis.shape[:3]),
        "flip_abs": max(flips, default=None),
        "why_not": first + ("; ".join(analysis.reasons) or "a rest point")
        if first
        else "; ".join(analysis.reasons),
    }


def counts(rows: list[dict]) -> dict[str, int]:
    """(predicted, simulated) pairs counted."""
    out = {}
    for r in rows:
        key = f"predicted {r['predicted']}, simulated {_verdict(r)}"
        out[key] = out.get(key, 0) + 1
    return out


def run_map(
    scenario,
    varies,
    out,
    at,
    start=(),
    overrides=(),
    friction="slip",
    zero=(),
    at_s=None,
    **options,
) -> list[dict]:
    fields = [f for f, _ in varies]
    grid = np.array(np.meshgrid(*[v for _, v in varies], indexing="ij")).reshape(len(varies), -1).T
    jobs = []
    for point in grid:
        sets = [*overrides, *(f"{f}={v:g}" for f, v in zip(fields, point, strict=True))]
        jobs.append(
            job(
                {f: f"{v:g}" for f, v in zip(fields, point, strict=True)},
                (scenario, sets),
                (scenario, [*sets, *start]),
                args=(at, friction, tuple(zero), at_s),
            )
        )
    outcome = run_jobs(jobs, out, worker=map_row, columns=COLUMNS, **options)
    outcome.require_no_failures()
    return outcome.rows


def _figure(rows, fields, path: Path) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 3.2 if len(fields) == 1 else 5))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    x = [float(r[fields[0]]) for r in rows]
    logs = [min(float(r[f]) for r in rows) > 0.0 for f in fields]  # log axes unless ≤ 0
    if len(fields) > 1:  # predicted above, simulated below each point
        y = [float(r[fields[1]]) for r in rows]
        if logs[1]:
            above, below = [v * 1.04 for v in y], [v / 1.04 for v in y]
        else:
            gap = 0.02 * (max(y) - min(y) or 1.0)
            above, below = [v + gap for v in y], [v - gap for v in y]
    else:
        above, below = [0.15] * len(rows), [-0.15] * len(rows)
    style = {"stable": ("o", "tab:green"), "unstable": ("X", "tab:red")}
    for r, xi, up, down in zip(rows, x, above, below, strict=True):
        marker, color = style.get(r["predicted"], ("s", "tab:gray"))
        ax.scatter(xi, up, marker=marker, color=color, s=60)
        ax.scatter(
            xi,
            down,
            marker="o" if r["stable"] else "X",
            color="tab:green" if r["stable"] else "tab:red",
            s=60,
            alpha=0.5,
        )
    ax.set_xscale("log" if logs[0] else "linear")
    ax.set_xlabel(fields[0])
    if len(fields) > 1:
        ax.set_yscale("log" if logs[1] else "linear")
        ax.set_ylabel(f"{fields[1]} (upper: predicted, lower: simulated)")
    else:
        ax.set_yticks([0.15, -0.15], ["predicted", "simulated"])
        ax.set_ylim(-0.6, 0.6)
    agree = sum(r["predicted"] == _verdict(r) for r in rows)
    ax.set_title(
        f"green ○ stable, red × unstable, grey □ undetermined; agree {agree}/{len(rows)}",
        fontsize=9,
    )
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def _table(rows, fields, sliding: bool = False) -> str:
    head = (
        "| "
        + " | ".join(fields)
        + (" | t [s]" if sliding else "")
        + " | simulated | F_N std last 2 s [N] | predicted | ρ | dominant [Hz] "
        + "| dominant mode's states | flip mode's \\|z\\| |\n"
    )
    head += "|---" * (len(fields) + 7 + sliding) + "|\n"
    lines = []
    for r in rows:
        freq, flip, rho = r["dominant [Hz]"], r["flip_abs"], r["spectral_radius"]
        lines.append(
            "| "
            + " | ".join(str(r[f]) for f in fields)
            + ((" | —" if r["at [s]"] is None else f" | {r['at [s]']:.3f}") if sliding else "")
            + f" | {'stable' if r['stable'] else '**unstable**'} | {r['F_N_std_last_2s [N]']:.3f}"
            + f" | {r['predicted']} | "
            + ("—" if rho is None else f"{rho:.5f} ± {r['fd_error'] or 0:.1g}")
            + " | "
            + ("—" if freq is None else f"{freq:.3g}")
            + f" | {r['dominant_states']} | "
            + ("—" if flip is None else f"{flip:.4f}")
            + " |"
            + (f" {r['why_not']}" if r["why_not"] else "")
        )
    return head + "\n".join(lines) + "\n"


def boundary(rows) -> int | None:
    """Index of the last grid point predicted stable before the first predicted
    unstable one, along a one-field grid (None: no such change)."""
    for i, (before, r) in enumerate(zip(rows, rows[1:], strict=False)):
        if before["predicted"] == "stable" and r["predicted"] == "unstable":
            return i
    return None


def near_boundary(rows, fields) -> list[bool]:
    """Per row, whether it is within one grid step of the predicted boundary. The
    boundary runs between two grid neighbours (one step apart along one field)
    predicted stable and unstable, half a step from each; every other row is more than
    one step from that crossing (1.5 steps along its line, √(1 + ¼) across it)."""
    axes = [sorted({float(r[f]) for r in rows}) for f in fields]

    def index(r) -> tuple[int, ...]:
        return tuple(axis.index(float(r[f])) for axis, f in zip(axes, fields, strict=True))

    predicted = {index(r): r["predicted"] for r in rows}
    other = {"stable": "unstable", "unstable": "stable"}
    near = []
    for r in rows:
        i = index(r)
        steps = [(*i[:k], i[k] + s, *i[k + 1 :]) for k in range(len(i)) for s in (-1, 1)]
        opposite = other.get(r["predicted"])
        near.append(opposite is not None and any(predicted.get(n) == opposite for n in steps))
    return near


def far_counts(rows, fields) -> tuple[int, int, int, int]:
    """Among the rows more than one grid step from the predicted boundary (the issue's
    criterion): (rows, agree, disagree, undetermined)."""
    far = [r for r, n in zip(rows, near_boundary(rows, fields), strict=True) if not n]
    agree = sum(r["predicted"] == _verdict(r) for r in far)
    open_ = sum(r["predicted"] == "undetermined" for r in far)
    return len(far), agree, len(far) - agree - open_, open_


def _derivative_reason(scenario, overrides, fields, rows) -> str:
    """For a derivative cut-off grid: the mode that goes unstable and the derivative's
    gain at that mode's frequency, computed from the scenario and the rows."""
    from contour_tracking.diagrams.scenario import load_scenario

    b = boundary(rows)
    if b is None or fields != ["controller.derivative.cutoff"]:
        return ""
    stable, unstable = rows[b], rows[b + 1]
    base = load_scenario(scenario, list(overrides))
    T, c, wall = base.controller.period, base.controller, base.wall

    def nyquist_gain(row) -> float:
        # first-order low-pass of the difference: H(z) = (1−α)(1−z⁻¹) / (T(1−α z⁻¹))
        alpha = np.exp(-2.0 * np.pi * float(row[fields[0]]) * T)
        return c.k_Df * (1.0 - alpha) * 2.0 / (T * (1.0 + alpha))

    flip = unstable["dominant_re"] is not None and unstable["dominant_re"] < 0.0
    return (
        "\n### The mode that goes unstable\n\n"
        f"Between cut-off {stable[fields[0]]} Hz (the flip mode's |z| = "
        f"{stable['flip_abs']:.4f}; ρ = {stable['spectral_radius']:.4f} ± "
        f"{stable['fd_error']:.1g} is a slow mode's) and {unstable[fields[0]]} Hz (ρ = "
        f"{unstable['spectral_radius']:.4f} ± {unstable['fd_error']:.1g}) the dominant mode "
        f"crosses the unit circle at {unstable['dominant [Hz]']:.4g} Hz"
        + (
            f" on the negative real axis (z < 0: a period-2 flip, the Nyquist 1/(2T) = "
            f"{0.5 / T:g} Hz)"
            if flip
            else ""
        )
        + f", largest in {unstable['dominant_states']}: the force derivative's loop.\n\n"
        "Why: the force difference d_F = (e_F(k) − e_F(k−1))/T of F = k·δ + k_b·δ̇ "
        "carries k_b·δ̈. At angular frequency ω the damper's part of F is k_b·ω/k times "
        "the spring's; at the Nyquist ω = π/T that is π·k_b/(k·T) = "
        f"{np.pi * wall.k_b_wall / (wall.k_wall * T):.3g}: there the difference sees "
        "mostly the wall damper's reaction to the tip's acceleration. The low-pass must "
        "attenuate it there: its gain at z = −1, "
        "k_Df·|H(−1)| = k_Df·2(1−α)/(T(1+α)) with α = exp(−2π f_c T), is "
        f"{nyquist_gain(stable):.3g} at {stable[fields[0]]} Hz and "
        f"{nyquist_gain(unstable):.3g} at {unstable[fields[0]]} Hz, against the "
        f"proportional k_Pf = {c.k_Pf:g}: the total force gain at the Nyquist frequency "
        f"goes from {c.k_Pf + nyquist_gain(stable):.3g} (stable) to "
        f"{c.k_Pf + nyquist_gain(unstable):.3g} (unstable).\n"
    )


def _point(scenario, overrides, fields, row):
    """The grid point's scenario."""
    from contour_tracking.diagrams.scenario import load_scenario

    return load_scenario(scenario, [*overrides, *(f"{f}={row[f]}" for f in fields)])


def _delay_margins(scenario, overrides, fields, rows) -> str:
    """For a grid over loop.delay_samples: at each point the phase margins' prediction
    of the real-loop study (diagrams/studies/loop_limits.py, docs/sweep_loop_limits.md)
    beside the linearised map's and the simulation's."""
    from contour_tracking.diagrams.studies.loop_limits import (
        largest_stable_scale,
        predicted_unstable,
    )

    if "loop.delay_samples" not in fields:
        return ""
    lines = [
        "\n### Against the phase margins of the real-loop study\n\n",
        "The loop-limits study (docs/sweep_loop_limits.md) predicts a break from the "
        "continuous loops' phase margins under the delay e^{−sτ}, τ = (d + ½)·T: the "
        "normal force loop and the tangential motion loop. At the same points:\n\n",
        "| " + " | ".join(fields) + " | simulated | linearised (this map) | margins: the "
        "first loop with φ_m ≤ 0 |\n",
        "|---" * (len(fields) + 3) + "|\n",
    ]
    agree = 0
    for r in rows:
        point = _point(scenario, overrides, fields, r)
        loop = predicted_unstable(point, point.loop.delay_samples, point.loop.actuator_bandwidth)
        agree += (loop is None) == r["stable"]
        lines.append(
            "| "
            + " | ".join(str(r[f]) for f in fields)
            + f" | {_verdict(r)} | {r['predicted']} | {loop or 'none (stable)'} |\n"
        )
    base = _point(scenario, overrides, fields, rows[0])
    delays = sorted({int(float(r["loop.delay_samples"])) for r in rows} - {0})
    scales = ", ".join(
        f"d = {d}: {largest_stable_scale(base, ('k_Pf',), 'normal', d) * base.controller.k_Pf:.3g}"
        for d in delays
    )
    lines.append(
        f"\nThe margins agree with the simulation at {agree} of {len(rows)} points. Their "
        "largest k_Pf keeping the normal force loop's phase margin positive (k_Df = "
        f"{base.controller.k_Df:g} as it is): {scales}; the tangential loop's margin "
        "does not depend on k_Pf.\n"
    )
    return "".join(lines)


def _fillet_lag(scenario, overrides, fields, rows) -> str:
    """For a grid on an estimated frame: the first-order filter's lag v·κ·τ behind a
    normal turning at v·κ (docs/sweep_frame_limits.md) at each point."""
    point = _point(scenario, overrides, fields, rows[0])
    frame, contour = point.controller.frame, point.wall.contour
    if not hasattr(frame, "cutoff") or not hasattr(contour, "fillet_radius"):
        return ""
    lines = [
        "\n### The estimate's lag on the fillet\n\n",
        "A first-order low-pass that follows a normal turning at ω = v·κ lags it by ω·τ, "
        "τ = 1/(2π f_c), once the turn has lasted a few τ (docs/sweep_frame_limits.md):\n\n",
        "| " + " | ".join(fields) + " | v·κ [rad/s] | τ [ms] | v·κ·τ [°] | "
        "simulated | predicted |\n",
        "|---" * (len(fields) + 5) + "|\n",
    ]
    for r in rows:
        point = _point(scenario, overrides, fields, r)
        v, radius = point.references.cruise_speed, point.wall.contour.fillet_radius
        tau = 1.0 / (2.0 * np.pi * point.controller.frame.cutoff)
        lines.append(
            "| "
            + " | ".join(str(r[f]) for f in fields)
            + f" | {v / radius:.3g} | {tau * 1e3:.3g} | {np.degrees(v / radius * tau):.3g} "
            f"| {_verdict(r)} | {r['predicted']} |\n"
        )
    return "".join(lines)


SECTION = "<!-- stability section: {} -->\n"  # the first line of a section file
INDEX = "stability.md"
KINDS = ("map", "adaptation", "note")  # the sections' order in INDEX


def write_index(out: Path) -> Path:
    """OUT/stability.md: every section file in OUT (maps by name, then the adaptation
    loop, then written notes on them: a file whose first line is SECTION of "note"),
    each under its own heading, with a list of them first."""
    from contour_tracking.diagrams.outputs import atomic_write_text

    found = {}
    for path in sorted(out.glob("*.md")):
        text = path.read_text(encoding="utf-8")
        for kind in KINDS:
            if text.startswith(SECTION.format(kind)):
                found.setdefault(kind, []).append((path, text[len(SECTION.format(kind)) :]))
    sections = [section for kind in KINDS for section in found.get(kind, [])]
    listing = "\n".join(
        f"- [{text.splitlines()[0].lstrip('# ')}]({path.name})" for path, text in sections
    )
    text = (
        "# Stability of the sampled loop\n\n"
        "Generated from the section files beside it (`contour stability-map ... --name "
        "NAME` writes NAME.md, `contour stability-adaptation` stability_adaptation.md, "
        "a note is written by hand; diagrams/studies/stability_map.py); the "
        "linearisation is docs/model.md §19.\n\n"
        + listing
        + "\n\n"
        + "\n".join(body for _, body in sections)
    )
    return atomic_write_text(out / INDEX, text)


def main(
    scenario: str,
    varies: list[str],
    out_dir=None,
    at: float = 8.0,
    start=(),
    overrides=(),
    friction: str = "slip",
    name: str = "stability_map",
    zero=(),
    at_s=None,
    **options,
) -> int:
    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text

    if not name or name != Path(name).name or name in (INDEX[:-3], "stability_adaptation"):
        raise MapError(
            f"--name {name!r}: expected a plain file name other than "
            "stability and stability_adaptation, e.g. stability_wall_period"
        )
    if at_s is not None and not 0.0 <= at_s < float("inf"):
        raise MapError(f"--at-s {at_s}: expected an arc length in [0, inf) m")
    parsed = [parse_vary(v) for v in varies]
    fields = [f for f, _ in parsed]
    out = Path(out_dir or "out")
    folder = out / name
    rows = run_map(
        scenario, parsed, folder, at, list(start), list(overrides), friction, zero, at_s, **options
    )
    where = (
        f"linearised at rest at t = {at:g} s over one controller period"
        if at_s is None
        else "linearised sliding, at the first sample at which its simulated tip reaches "
        f"s = {at_s:g} m (column t), over one controller period by the frozen-time "
        "Jacobian (docs/model.md §19: a point sliding on an arc is no fixed point of "
        "the one-period map, so its ρ is an indicator, not a proof)"
    )
    markdown, picture = out / f"{name}.md", out / f"{name}.png"
    with after_the_runs(folder / RESULTS, len(rows), [markdown, picture, out / INDEX]) as kept:
        tally = "\n".join(f"- {k}: {v}" for k, v in sorted(counts(rows).items()))
        agree = sum(r["predicted"] == _verdict(r) for r in rows)
        open_ = sum(r["predicted"] == "undetermined" for r in rows)
        far = far_counts(rows, fields)
        text = (
            SECTION.format("map") + f"## Map: {' × '.join(fields)} on {scenario}\n\n"
            f"Generated by `contour stability-map {scenario} "
            + " ".join(f"--vary {v}" for v in varies)
            + "".join(f" --set {s}" for s in overrides)
            + "".join(f" --start-set {s}" for s in start)
            + "".join(f" --start-zero {z}" for z in zero)
            + (f" --at {at:g}" if at_s is None else f" --at-s {at_s:g}")
            + f" --friction {friction} --name {name}`. Each grid point is "
            "simulated (*simulated*: the derivative study's criterion, "
            f"diagrams.metrics.stability) and {where} (*predicted*: the spectral radius "
            "ρ of the one-period map's Jacobian ± its finite-difference error, "
            "docs/model.md §19), with the joint "
            f"friction {FRICTION_TEXT[friction]}; *unstable* when some mode's |z| − 1 "
            "exceeds its error, *stable* when every mode is inside by more than its "
            "error, *undetermined* when no operating point could be judged or, none "
            "being clearly outside, a mode is within its error of 1. The results: "
            f"{folder.name}/{RESULTS}.\n\n"
            f"### Agreement: {agree} of {len(rows)} agree, {len(rows) - agree - open_} "
            f"disagree, {open_} undetermined\n\n"
            + tally
            + f"\n\nMore than one grid step from the predicted boundary (a stable and an "
            f"unstable prediction one step apart along one field): {far[0]} rows, {far[1]} "
            f"agree, {far[2]} disagree, {far[3]} undetermined."
            + "\n\n### Grid\n\n"
            + _table(rows, fields, at_s is not None)
            + f"\n![map]({picture.name})\n"
            + _derivative_reason(scenario, overrides, fields, rows)
            + _delay_margins(scenario, overrides, fields, rows)
            + _fillet_lag(scenario, overrides, fields, rows)
        )
        kept.done(atomic_write_text(markdown, text))
        kept.done(atomic_write(picture, lambda tmp: _figure(rows, fields, tmp)))
        kept.done(write_index(out))
    print(text)
    print(f"wrote {markdown}, {picture}, {out / INDEX} and {folder}/{RESULTS}")
    return 0


def adaptation_text(scenario: str, overrides, at: float, start) -> str:
    """The tuner's adaptation time scale against the loop's slowest stable mode, from
    the scenario's λ and rule strengths, its simulated gains, and its loop linearised
    at `at` with the gains frozen (the section of OUT/stability_adaptation.md)."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.scenario import load_scenario
    from contour_tracking.diagrams.stability import analyse
    from contour_tracking.systems.fuzzy_tuner import FuzzyTunerParameters

    base = load_scenario(scenario, list(overrides))
    p = base.feedforward
    if not isinstance(p, FuzzyTunerParameters):
        raise MapError(
            f"{scenario}: its feedforward is not the fuzzy tuner (FuzzyTunerParameters)"
        )
    T, lam = base.controller.period, p.learning_rate
    strengths = {n: getattr(p.rules, n) for n in ("dK_SS", "dK_SB", "dK_BS", "dK_BB")}
    fastest = max(strengths.values())
    rules = ", ".join(f"{k} {v:g}" for k, v in strengths.items())
    logs = simulate(base).logs
    t = logs["t"]
    analysis = analyse(base, at, start=load_scenario(scenario, [*overrides, *start]))
    stable = [m for m in analysis.modes if abs(m.z) < 1.0 and m.frequency is not None]
    slow = max(stable, key=lambda m: abs(m.z), default=None)
    flips = [m for m in stable if m.z.real < 0.0 and m.z.imag == 0.0]
    flip = max(flips, key=lambda m: abs(m.z), default=None)
    tau_slow = None if slow is None else -T / np.log(abs(slow.z))
    lines = [
        SECTION.format("adaptation"),
        f"## The tuner's adaptation loop on {scenario}\n\n",
        f"Generated by `contour stability-adaptation {scenario}"
        + "".join(f" --set {s}" for s in overrides)
        + "".join(f" --start-set {s}" for s in start)
        + f" --at {at:g}`. The maps hold the tuner's gains frozen (docs/model.md §19). "
        f"Each sample moves a gain by λ·ΔK·sgn(e) (eq. 4.2-4.3), λ = {lam:g}, ΔK at most "
        f"the largest rule strength {fastest:g} ({rules}), "
        f"T = {T * 1e3:g} ms.\n\n",
        "| gain | initial | at most per sample λ·ΔK_max | time to move by its initial size "
        "at that rate | simulated: largest change in one sample | simulated: shortest "
        "K/K̇ | total change over the run | change per second in the 1 s before --at |\n",
        "|---|---|---|---|---|---|---|---|\n",
    ]
    quickest = None
    for name, initial in zip(("k_V", "k_F"), p.initial_gains, strict=True):
        k = logs[name]
        step = np.abs(np.diff(k))
        rate = step / T
        with np.errstate(divide="ignore"):
            own = np.min(np.abs(k[1:]) / rate) if rate.max() > 0 else np.inf
        recent = (t > at - 1.0) & (t <= at)
        late = abs(k[recent][-1] - k[recent][0]) / 1.0 if recent.sum() > 1 else 0.0
        move = abs(initial) * T / (lam * fastest) if lam * fastest > 0 else np.inf
        quickest = move if quickest is None else min(quickest, move)
        lines.append(
            f"| {name} | {initial:g} | {lam * fastest:.3g} | {move:.3g} s | "
            f"{step.max():.3g} | {own:.3g} s | {k[-1] - k[0]:+.3g} | {late:.3g} /s |\n"
        )
    if slow is not None:
        shape = (
            ", ".join(c["state"] for c in analysis.shape[:3]) if slow is analysis.modes[0] else ""
        )
        lines.append(
            f"\nThe loop with the gains frozen, linearised at rest at t = {analysis.time:g} s "
            f"({analysis.verdict}, ρ = {analysis.spectral_radius:.6f}): its slowest stable "
            f"mode has |z| = {abs(slow.z):.6f}, time constant τ = −T/ln|z| = "
            f"{tau_slow:.3g} s" + (f" (largest in {shape})" if shape else "") + "; "
            f"the gains need at least {quickest:.3g} s to move by their own size, "
            f"{quickest / tau_slow:.2g} times that τ"
            + (
                f"; the period-2 flip mode that crosses in the maps has |z| = {abs(flip.z):.4f}, "
                f"τ = {-T / np.log(abs(flip.z)) * 1e3:.3g} ms, "
                f"{quickest / (-T / np.log(abs(flip.z))):.3g} times faster than the gains"
                if flip is not None
                else ""
            )
            + ".\n"
        )
    if analysis.verdict == "undetermined":
        lines.append(f"\nNo verdict for the frozen loop: {'; '.join(analysis.reasons)}.\n")
    return "".join(lines)


def adaptation_main(scenario: str, out_dir=None, at: float = 8.0, start=(), overrides=()) -> int:
    from contour_tracking.diagrams.outputs import atomic_write_text

    out = Path(out_dir or "out")
    out.mkdir(parents=True, exist_ok=True)
    text = adaptation_text(scenario, overrides, at, start)
    atomic_write_text(out / "stability_adaptation.md", text)
    write_index(out)
    print(text)
    print(f"wrote {out}/stability_adaptation.md and {out / INDEX}")
    return 0
