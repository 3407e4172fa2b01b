"""What the thesis's k_Df = 0.1 does at 2 ms: raw difference vs low-pass cut-offs (SPEC §3).

Runs both thesis scenarios with the raw one-step difference, with a first-order low-pass
filter at each cut-off of CUTOFFS, and with the derivative term off (k_Df = 0) as the
reference, and writes `derivative_study.md` (a table) and `derivative_study.png`.

A run counts as stable when, after the first-contact transient, the tool never leaves
the wall and the normal force's standard deviation over the last 2 s is below
STABLE_FORCE_STD. Regenerate with `contour study-derivative`.
"""

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

CUTOFFS = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0, 15.0, 20.0, 50.0, 100.0, 200.0]  # Hz
SCENARIOS = ["thesis_ch3", "thesis_ch4"]
STABLE_FORCE_STD = 1.0  # N, over the last 2 s: a settled force loop, not a limit cycle
MARGIN = 2.0  # the default cut-off is stable, and so is every grid cut-off up to 2× it


def _variants() -> list[tuple[str, list[str]]]:
    variants = [("no derivative (k_Df = 0)", ["controller.k_Df=0"])]
    variants.append(("raw difference", ["controller.derivative_cutoff=null"]))
    variants += [(f"{c:g} Hz", [f"controller.derivative_cutoff={c}"]) for c in CUTOFFS]
    return variants


def _run(job: tuple[str, str, list[str]]) -> dict:
    """One run in a worker: plain names in, plain numbers out."""
    from diagrams.build import simulate
    from diagrams.metrics import compute_metrics
    from diagrams.scenario import load_scenario

    scenario_name, label, overrides = job
    result = simulate(load_scenario(scenario_name, overrides))
    logs, metrics = result.logs, compute_metrics(result.logs)
    t, F_N = logs["t"], logs["F_N"]
    after = t >= metrics["window"][0]
    last = t >= t[-1] - 2.0
    lost_contact = bool(np.any(F_N[after] <= 0.0))
    force_std = float(np.std(F_N[last]))
    return {
        "scenario": scenario_name,
        "variant": label,
        "diverged": None if result.diverged is None else str(result.diverged),
        "F_min": metrics["normal_force"]["min"],
        "F_max": metrics["normal_force"]["max"],
        "force_rms_error": metrics["normal_force_error"]["rms"],
        "lost_contact": lost_contact,
        "force_std_last_2s": force_std,
        "stable": result.diverged is None and not lost_contact and force_std < STABLE_FORCE_STD,
    }


def run_study(workers: int = 2) -> list[dict]:
    jobs = [(s, label, ov) for s in SCENARIOS for label, ov in _variants()]
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(_run, jobs))


def choose_cutoff(rows: list[dict]) -> float | None:
    """The highest grid cut-off that is stable in both scenarios, with every grid cut-off
    up to MARGIN times it stable too (so the default sits well inside the stable range)."""
    stable = {c: all(r["stable"] for r in rows if r["variant"] == f"{c:g} Hz") for c in CUTOFFS}
    good = [c for c in CUTOFFS if all(stable[d] for d in CUTOFFS if d <= MARGIN * c)]
    return max(good) if good else None


def _table(rows: list[dict]) -> str:
    head = (
        "| scenario | derivative | F_N min [N] | F_N max [N] | force RMS error [N] "
        "| lost contact | F_N std, last 2 s [N] | stable |\n|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['scenario']} | {r['variant']} | {r['F_min']:.2f} | {r['F_max']:.2f} | "
        f"{r['force_rms_error']:.3f} | {'yes' if r['lost_contact'] else 'no'} | "
        f"{r['force_std_last_2s']:.3f} | {'yes' if r['stable'] else '**no**'} |"
        + (f" diverged: {r['diverged']}" if r["diverged"] else "")
        for r in rows
    ]
    return head + "\n".join(lines) + "\n"


def _figure(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for scenario, marker in zip(SCENARIOS, "os", strict=True):
        mine = {r["variant"]: r for r in rows if r["scenario"] == scenario}
        errors = [mine[f"{c:g} Hz"]["force_rms_error"] for c in CUTOFFS]
        (line,) = ax.plot(CUTOFFS, errors, marker=marker, label=f"{scenario}, low-pass")
        ax.axhline(
            mine["raw difference"]["force_rms_error"],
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
    plt.close(fig)


def main(out_dir: str = "docs") -> int:
    from diagrams.outputs import atomic_write, atomic_write_text

    out = Path(out_dir)
    rows = run_study()
    chosen = choose_cutoff(rows)
    verdict = (
        f"\nChosen default cut-off: **{chosen:g} Hz**: the highest grid cut-off that is "
        f"stable in both scenarios with every grid cut-off up to {MARGIN:g}× it stable too.\n"
        if chosen is not None
        else "\nNo cut-off on the grid is stable in both scenarios.\n"
    )
    text = (
        "# Derivative filter study\n\n"
        "Generated by `contour study-derivative` (diagrams/derivative_study.py). Thesis "
        "gains (Table 3.2.2, k_Df = 0.1) at the 2 ms sampling period; each scenario with "
        "its other defaults. *Stable*: after the first-contact transient the tool never "
        f"leaves the wall and F_N's standard deviation over the last 2 s is below "
        f"{STABLE_FORCE_STD} N.\n\n" + _table(rows) + verdict
    )
    atomic_write_text(out / "derivative_study.md", text)
    atomic_write(out / "derivative_study.png", lambda tmp: _figure(rows, tmp))
    print(text)
    return 0
