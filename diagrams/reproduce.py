"""`contour reproduce`: both thesis experiments, every figure, and the report.

Writes OUT/thesis_ch3/ and OUT/thesis_ch4/ (logs, metrics, scenario, diagram), the
figures of both chapters in OUT/figures/, and OUT/report.md, which puts each number the
thesis states beside ours (diagrams/claims.py says how each is judged).
"""

import json
import time
from pathlib import Path

import numpy as np

from diagrams.build import build_diagram, simulate
from diagrams.claims import Claim, chapter3_claims, chapter4_claims
from diagrams.metrics import TRANSIENT
from diagrams.outputs import atomic_write_text, provenance, write_diagram_picture, write_run
from diagrams.scenario import Scenario, load_scenario

REPO_DOCS = Path(__file__).resolve().parent.parent / "docs"


def _run(name: str, out: Path) -> tuple[Scenario, dict, dict]:
    scenario = load_scenario(name)
    built = build_diagram(scenario)
    result = simulate(scenario, built)
    if result.diverged is not None:
        raise RuntimeError(f"{name}: {result.diverged}")
    metrics = write_run(result, scenario, out / name)
    write_diagram_picture(built.diagram.GetGraphvizString(), out / name)
    return scenario, result.logs, metrics


def _claims_table(claims: list[Claim]) -> str:
    rows = [
        "| ch. | thesis says | thesis | ours | criterion | holds |",
        "|---|---|---|---|---|---|",
    ]
    rows += [
        f"| {c.chapter} | {c.claim} | {c.thesis} | {c.ours} | {c.criterion} | "
        f"{'yes' if c.holds else '**no**'} |"
        for c in claims
    ]
    return "\n".join(rows) + "\n"


def _comparison_table(constant: dict, fuzzy: dict) -> str:
    def row(label, key, scale, unit):
        c, f = constant[key]["rms"] * scale, fuzzy[key]["rms"] * scale
        return f"| {label} [{unit}] | {c:.4g} | {f:.4g} | {f / c:.3g} |"

    return (
        "\n".join(
            [
                "| RMS after the first-contact transient | constant gains (ch. 3) | "
                "fuzzy tuning (ch. 4) | fuzzy / constant |",
                "|---|---|---|---|",
                row("normal force error F_ref − F_N", "normal_force_error", 1.0, "N"),
                row("tangential position error y_ref − y", "tangential_position_error", 1e3, "mm"),
            ]
        )
        + "\n"
    )


def _calibration() -> dict | None:
    """The calibration study's record (docs/calibration.json), when it is present."""
    path = REPO_DOCS / "calibration.json"
    return json.loads(path.read_text()) if path.is_file() else None


def _calibration_section(scenario: Scenario, calibration: dict | None) -> str:
    f, s, c = scenario.friction, scenario.start, scenario.controller
    ours = {
        "Fc1": f.Fc1,
        "Fc2": f.Fc2,
        "tip": list(s.tip),
        "elbow_sign": s.elbow_sign,
        "cutoff": c.derivative.cutoff,
    }
    if calibration is None:
        how = "**not calibrated**: docs/calibration.json is missing"
    elif all(calibration["chosen"][k] == v for k, v in ours.items()):
        n = calibration["stability_counts"]["runs"]
        how = (
            f"chosen together by the calibration study ({n} runs of thesis_ch3, scored "
            "against the chapter 3 numbers only, admissible only where the neighbouring "
            "cut-offs are stable too; `contour calibrate`, docs/calibration.md)"
        )
    else:
        how = "**differs from the calibration study's choice** (docs/calibration.md)"
    sim = scenario.simulator
    rows = [
        "| unknown (SPEC §7) | assumed value | how it was chosen |",
        "|---|---|---|",
        f"| Coulomb friction F_c1, F_c2 | {f.Fc1:g}, {f.Fc2:g} N·m (tanh, scale "
        f"{f.velocity_scale:g} rad/s) | {how} |",
        f"| start pose | tool tip at ({s.tip[0]:g}, {s.tip[1]:g}) m, elbow sign "
        f"{s.elbow_sign:+d} | the same study |",
        f"| derivative implementation | first-order low-pass at {c.derivative.cutoff:g} Hz "
        "on the one-step difference | the same study; docs/derivative_study.md shows the "
        "raw difference failing and the band of cut-offs that settle |",
        f"| simulated duration | {scenario.duration:g} s | beyond the 8 s at which the "
        "thesis reads a steady state |",
        f"| integrator | {sim.integration_scheme}, accuracy {sim.accuracy:g}; continuous "
        f"plant; controller sampled every {c.period * 1e3:g} ms, zero-order hold | Drake's "
        "default error-controlled integrator |",
    ]
    return "\n".join(rows) + "\n"


def _differences(
    claims: list[Claim], calibration: dict | None, scenario4: Scenario, logs4: dict
) -> str:
    failed = [c for c in claims if not c.holds]
    if not failed:
        return "Every claim holds by its criterion.\n"
    lines = [
        "Claims that do not hold by their criterion (nothing was tuned to chapter 4; the "
        "unknowns were fixed on chapter 3 alone):",
        "",
        *(f'- Chapter {c.chapter}, "{c.claim}": ours {c.ours}.' for c in failed),
        "",
    ]
    reach = (calibration or {}).get("reach_admissible", {}).get("e_min")
    if reach is not None and not reach["thesis_inside"]:
        lines.append(
            "Our tangential error is one-sided: across every admissible setting of the "
            f"calibration grid its minimum lies between {reach['grid_min']:.4f} and "
            f"{reach['grid_max']:.4f} m, never near the thesis's −0.01 m. The tool lags the "
            "moving reference (joint friction resists the slide until the velocity loop's "
            "integral overcomes it) and never gets ahead of it."
        )
    if any("normal force error is smaller" in c.claim for c in failed):
        tuner = scenario4.feedforward
        big = tuner.gamma_corners.big
        over = np.flatnonzero(logs4["gamma"][:, 0] >= big)
        k_F = logs4["k_F"]
        rate = tuner.learning_rate * tuner.rules.dK_BB / tuner.period
        if over.size:
            lines.append(
                f"With the calibrated friction the fuzzy tuner does not lower the normal force "
                f"error. Γ1 (cumulative, eq. 4.1) passes Γ_Big = {big:g} at "
                f"t = {logs4['t'][over[0]]:.2f} s, at first contact, and never falls back, so "
                f"from then on only rules B (ΔK = {tuner.rules.dK_SB:g}) and D "
                f"(ΔK = {tuner.rules.dK_BB:g}) fire: k_F moves by at most "
                f"λ·ΔK_RBB = {rate:.2g} per second in the direction of the error's sign. It "
                f"rises to {k_F.max():.2f} while friction holds the force low during the "
                f"move and ends at {k_F[-1]:.2f}; the constant 1.5 of chapter 3 lies inside "
                "that excursion. Without friction the tuner does remove the constant gains' "
                "static force error (tests/test_thesis_ch4.py asserts it), and with a "
                "forgetting factor on Γ the ablation `contour ablate "
                "ablations/feedforward.yaml` compares the variants."
            )
    return "\n".join(lines) + "\n"


def write_report(out: Path, ch3: tuple, ch4: tuple, figures: list[Path], seconds: float) -> str:
    (s3, logs3, m3), (s4, logs4, m4) = ch3, ch4
    claims = chapter3_claims(logs3) + chapter4_claims(logs4, logs3)
    calibration = _calibration()
    held = sum(c.holds for c in claims)
    figure_links = "\n".join(f"- [{p.name}](figures/{p.name})" for p in figures)
    text = f"""# Reproduction report

Thesis: Bahçeci (2013), *Robotic Contour Tracking with Adaptive Feedforward Control by
Fuzzy Online Tuning*. Generated by `contour reproduce` in {seconds:.1f} s
(git {provenance()["git_commit"]}, Drake {provenance()["drake_version"]}). Statistics
are taken after the first-contact transient: from first contact + {TRANSIENT:g} s to
the end (chapter 3 from t = {m3["window"][0]:.3f} s, chapter 4 from
t = {m4["window"][0]:.3f} s).

## The thesis's numbers beside ours

{held} of {len(claims)} claims hold.

{_claims_table(claims)}
## Constant gains against fuzzy tuning

{_comparison_table(m3, m4)}
First contact: {m3["first_contact_time"]:.3f} s (constant), {m4["first_contact_time"]:.3f} s
(fuzzy). Final gains with fuzzy tuning: k_V = {logs4["k_V"][-1]:.4f},
k_F = {logs4["k_F"][-1]:.4f} (from 1, figure 4.8).

## Assumed values of the unknowns

{_calibration_section(s3, calibration)}
## Differences

{_differences(claims, calibration, s4, logs4)}
## Figures

{figure_links}
"""
    atomic_write_text(out / "report.md", text)
    atomic_write_text(
        out / "claims.json", json.dumps([c.__dict__ for c in claims], indent=2) + "\n"
    )
    return text


def main(out_dir: str = "out/reproduce") -> int:
    from diagrams.figures import write_chapter3_figures, write_chapter4_figures

    start = time.perf_counter()
    out = Path(out_dir)
    ch3 = _run("thesis_ch3", out)
    ch4 = _run("thesis_ch4", out)
    wall = ch3[0].wall.line.geometry()
    figures = write_chapter3_figures(ch3[1], wall, out / "figures")
    figures += write_chapter4_figures(ch4[1], ch3[1], wall, ch4[0].feedforward, out / "figures")
    text = write_report(out, ch3, ch4, figures, time.perf_counter() - start)
    print(text.split("## Assumed")[0])
    print(f"wrote {out}/report.md, {len(figures)} figures, both runs' folders")
    return 0
