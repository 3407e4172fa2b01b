"""`contour reproduce`: both thesis experiments, every figure, and the report.

Writes OUT/thesis_ch3/ and OUT/thesis_ch4/ (logs, metrics, scenario, diagram), the
figures of both chapters in OUT/figures/, and OUT/report.md, which puts each number the
thesis states beside ours (diagrams/studies/claims.py says how each is judged).
Nothing under docs/ is read: the assumed values are the scenario files', and the studies
that chose and judged them (docs/calibration.md, docs/claim_robustness.md) are named.
"""

import json
import time
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.build import build_diagram
from contour_tracking.diagrams.metrics import SETTLE_AFTER_BOUNCING, SETTLED_CONTACT
from contour_tracking.diagrams.outputs import (
    KeptSoFar,
    RunFolder,
    atomic_write_text,
    finish_run,
    provenance,
    write_diagram_picture,
    write_run_logs,
)
from contour_tracking.diagrams.replay import write_replay
from contour_tracking.diagrams.scenario import Scenario, load_scenario
from contour_tracking.diagrams.studies.calibration import settings
from contour_tracking.diagrams.studies.claims import (
    WINDOW_RULES,
    Claim,
    all_claims,
    chapter4_claims,
)
from contour_tracking.diagrams.studies.runner import simulate_scenarios

# The other reading of which error tunes k_V (FuzzyTunerParameters.velocity_gain_error).
VELOCITY_ERROR = ["feedforward.velocity_gain_error=velocity"]


# The runs of the report: (folder, scenario, overrides).
RUNS = [
    ("thesis_ch3", "thesis_ch3", []),
    ("thesis_ch4", "thesis_ch4", []),
    ("thesis_ch4_velocity_error", "thesis_ch4", VELOCITY_ERROR),
]


def _runs(
    out: Path, workers: int, kept: KeptSoFar | None = None
) -> list[tuple[Scenario, dict, dict]]:
    """(scenario, logs, metrics) of each of RUNS, through the study runner, each folder
    written under `out` as `contour run` writes its own: aside, then swapped in whole
    (RunFolder), a previous reproduction's folder replaced; each marked done in `kept`."""
    results = simulate_scenarios([(name, ov) for _, name, ov in RUNS], workers=workers)
    runs = []
    for (folder, name, overrides), result in zip(RUNS, results, strict=True):
        if result.diverged is not None:
            raise RuntimeError(f"{name}: {result.diverged}")
        scenario = load_scenario(name, overrides)
        with RunFolder(out / folder, overwrite=True) as staging:
            metrics = write_run_logs(result, scenario, staging)
            built = build_diagram(scenario)
            write_diagram_picture(built.diagram, staging, built.layout)
            write_replay(result.logs, scenario, staging / "replay.html")
            metrics = finish_run(staging, metrics)  # metrics.json last: it lists the others
        if kept is not None:
            kept.done(out / folder)
        runs.append((scenario, result.logs, metrics))
    return runs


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
                "| RMS over the statistics window | constant gains (ch. 3) | "
                "fuzzy tuning (ch. 4) | fuzzy / constant |",
                "|---|---|---|---|",
                row("normal force error F_ref − F_N", "normal_force_error", 1.0, "N"),
                row("tangential position error y_ref − y", "tangential_position_error", 1e3, "mm"),
            ]
        )
        + "\n"
    )


def _contact_table(m3: dict, m4: dict) -> str:
    def row(label, key, fmt, unit):
        cells = [
            "–" if m[key] is None else format(m[key], fmt) if fmt else str(m[key])
            for m in (m3, m4)
        ]
        return f"| {label}{f' [{unit}]' if unit else ''} | {cells[0]} | {cells[1]} |"

    saturation = [", ".join(f"{v:.1%}" for v in m["torque_saturation"]) for m in (m3, m4)]
    return (
        "\n".join(
            [
                "| contact | constant gains (ch. 3) | fuzzy tuning (ch. 4) |",
                "|---|---|---|",
                row("status", "status", "", ""),
                row("first contact", "first_contact_time", ".3f", "s"),
                row("lift-offs after first contact", "lift_offs", "", ""),
                row("time off the wall after first contact", "time_off_wall", ".3f", "s"),
                row("bouncing over (landing that holds)", "bouncing_end_time", ".3f", "s"),
                row("impact peak force", "impact_peak_force", ".1f", "N"),
                f"| statistics from [s] | {m3['window'][0]:.3f} | {m4['window'][0]:.3f} |",
                f"| motors clamping the command (base, elbow) | {saturation[0]} | "
                f"{saturation[1]} |",
            ]
        )
        + "\n"
    )


def _window_table(logs3: dict, logs4: dict) -> str:
    """Every claim's verdict with the statistics window of each of WINDOW_RULES."""
    verdicts = [all_claims(logs3, logs4, rule) for _, rule in WINDOW_RULES]
    head = (
        "| ch. | claim | "
        + " | ".join(f"from {label}" for label, _ in WINDOW_RULES)
        + " |\n"
        + "|---" * (2 + len(WINDOW_RULES))
        + "|\n"
    )
    lines = []
    for i, claim in enumerate(verdicts[0]):
        column = [v[i] for v in verdicts]
        cells = " | ".join(f"{'yes' if c.holds else '**no**'}: {c.ours}" for c in column)
        lines.append(f"| {claim.chapter} | {claim.claim} | {cells} |")
    return head + "\n".join(lines) + "\n"


def _robustness_section(claims: list[Claim], robustness: dict | None) -> str:
    """Each claim's share of the calibration's admissible settings, from the claim
    study's record when one is given (`--claim-robustness FILE`), else where to find it."""
    if robustness is not None:
        return _shares_table(claims, robustness)
    return (
        f"docs/claim_robustness.md (`contour study-claims`) judges the {len(claims)} claims "
        "by the same criteria, with no retuning, at every admissible setting of the "
        "calibration (friction × start pose × cut-off, docs/calibration.md): the share of "
        "settings in which each holds under every window rule above, and which claims hold "
        "together in no setting.\n"
    )


def _shares_table(claims: list[Claim], robustness: dict) -> str:
    from contour_tracking.diagrams.studies.claim_robustness import (
        held_counts,
        never_holding,
        never_together,
        shares,
    )

    if robustness["claims"] != [c.claim for c in claims]:
        raise ValueError("the claim study's record was made for other claims")
    results, label = robustness["results"], WINDOW_RULES[0][0]
    rows = ["| ch. | claim | here | share of admissible settings |", "|---|---|---|---|"]
    rows += [
        f"| {c.chapter} | {c.claim} | {'holds' if c.holds else '**fails**'} | {s:.0%} |"
        for c, s in zip(claims, shares(results, label), strict=True)
    ]
    counts = held_counts(results, label)
    nowhere = "; ".join(f"“{claims[i].claim}”" for i in never_holding(results, label))
    pairs = "; ".join(
        f"“{claims[i].claim}” with “{claims[j].claim}”" for i, j in never_together(results, label)
    )
    return (
        f"Over the calibration's {len(results)} admissible settings (docs/calibration.md; "
        "docs/claim_robustness.md gives each share under every window rule), judged with "
        "no retuning:\n\n"
        + "\n".join(rows)
        + f"\n\nAt most {max(counts)} of the {len(claims)} claims hold in any one setting. "
        + (f"Hold in no setting: {nowhere}. " if nowhere else "")
        + (f"Each holds somewhere, but never together: {pairs}." if pairs else "")
        + "\n"
    )


def _unknowns_section(s3: Scenario, logs3: dict, logs4: dict, velocity: tuple) -> str:
    from contour_tracking.diagrams.studies.claims import STEADY_WINDOW

    duration = s3.duration
    _, logs_v, m_v = velocity
    position = {c.claim: c for c in chapter4_claims(logs4, logs3)}
    by_velocity = chapter4_claims(logs_v, logs3)
    rows = [
        "| ch. 4 claim | k_V from the position error e_s (default) | k_V from the velocity "
        "error e_V |",
        "|---|---|---|",
    ]
    rows += [
        f"| {c.claim} | {'yes' if position[c.claim].holds else '**no**'}: "
        f"{position[c.claim].ours} | {'yes' if c.holds else '**no**'}: {c.ours} |"
        for c in by_velocity
    ]
    return (
        f"- **The simulated duration** ({duration:g} s, not given by the thesis). Chapter "
        f'3\'s "no steady state" is judged on the last {STEADY_WINDOW:g} s, t ≥ '
        f'{duration - STEADY_WINDOW:g} s, and chapter 4\'s "steady after 8 seconds" on '
        f"t ≥ 8 s: at {duration:g} s these are nearly the same window, so the two claims "
        "nearly contradict each other by construction (a run steady there fails the first "
        "and passes the second). A longer run would separate them; the thesis gives no "
        "duration to settle which.\n"
        "- **k_V's error input.** The thesis says the k_V rule base takes \"tangential "
        'velocity errors" in one place and "the y-directional position error" in '
        "another. The position error is the default "
        "(`feedforward.velocity_gain_error: position`); the other reading, run as "
        "`thesis_ch4` with `--set feedforward.velocity_gain_error=velocity` (same corners "
        f"0.1 / 1, in m/s), gives the table below. k_V ends at {logs4['k_V'][-1]:.4f} "
        f"with the position error and {logs_v['k_V'][-1]:.4f} with the velocity error: "
        "both errors stay far below their E_Small corner, so either way only rules A "
        "and B act and k_V hardly moves.\n\n" + "\n".join(rows) + "\n"
    )


def _calibration_section(scenario: Scenario) -> str:
    f, s, c = scenario.friction, scenario.start, scenario.controller
    how = (
        f"chosen together by the calibration study ({len(settings())} runs of thesis_ch3, "
        "scored against the chapter 3 numbers only, admissible only where the neighbouring "
        "cut-offs are stable too; `contour calibrate`, docs/calibration.md); "
        "tests/test_calibration.py holds both scenario files and the defaults to the "
        "choice the study records in docs/calibration.json"
    )
    sim = scenario.simulator
    rows = [
        "| unknown (docs/model.md §15) | assumed value | how it was chosen |",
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
        "default error-controlled scheme, at an accuracy where every reported number holds "
        "to its tolerance of a run at 1e-8 (docs/convergence.md) |",
    ]
    return "\n".join(rows) + "\n"


def _differences(claims: list[Claim], m3: dict, scenario4: Scenario, logs4: dict) -> str:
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
    y = m3["tangential_position_error"]
    if y["min"] is not None and y["min"] >= 0:
        lines.append(
            "Our tangential error is one-sided: over chapter 3's statistics window it runs "
            f"from {y['min']:.4f} to {y['max']:.4f} m, never below zero, let alone near the "
            "thesis's −0.01 m. The tool lags the moving reference (joint friction resists "
            "the slide until the velocity loop's integral overcomes it) and never gets ahead "
            "of it. docs/calibration.md gives the range of that minimum over every "
            "admissible setting of the calibration grid."
        )
    if any("normal force error is smaller" in c.claim for c in failed):
        tuner = scenario4.feedforward
        big = tuner.gamma_corners.big
        over = np.flatnonzero(logs4["gamma"][:, 0] >= big)
        k_F = logs4["k_F"]
        rate = tuner.learning_rate * tuner.rules.dK_BB / scenario4.controller.period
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


def write_report(
    out: Path,
    ch3: tuple,
    ch4: tuple,
    velocity: tuple,
    figures: list[Path],
    seconds: float,
    kept: KeptSoFar,
    robustness: dict | None = None,
) -> str:
    """report.md and claims.json, each marked done in `kept` once written; `velocity`
    is thesis_ch4 with k_V tuned from e_V, `robustness` the claim study's record
    (claim_robustness.json) if one is given."""
    (s3, logs3, m3), (s4, logs4, m4) = ch3, ch4
    claims = all_claims(logs3, logs4)
    held = sum(c.holds for c in claims)
    figure_links = "\n".join(f"- [{p.name}](figures/{p.name})" for p in figures)
    text = f"""# Reproduction report

Thesis: Bahçeci (2013), *Robotic Contour Tracking with Adaptive Feedforward Control by
Fuzzy Online Tuning*. Generated by `contour reproduce` in {seconds:.1f} s
(git {provenance()["git_commit"]}, Drake {provenance()["drake_version"]}). Statistics
are taken after the first-contact bouncing: from {SETTLE_AFTER_BOUNCING:g} s after the
landing that begins the first contact lasting {SETTLED_CONTACT:g} s, to the end
(chapter 3 from t = {m3["window"][0]:.3f} s, chapter 4 from t = {m4["window"][0]:.3f} s).
Each log row is one 2 ms sample; the gain applied at sample k is K(k) of eq. 4.2,
computed from the errors and Γ of sample k − 1, and Γ(0) = 0.

## The thesis's numbers beside ours

{held} of {len(claims)} claims hold.

{_claims_table(claims)}
## How firm each verdict is

### With the statistics window starting elsewhere

{_window_table(logs3, logs4)}
### Over the calibration's admissible settings

{_robustness_section(claims, robustness)}
## Constant gains against fuzzy tuning

{_comparison_table(m3, m4)}
{_contact_table(m3, m4)}
Final gains with fuzzy tuning: k_V = {logs4["k_V"][-1]:.4f}, k_F = {logs4["k_F"][-1]:.4f}
(from 1, figure 4.8).

## Assumed values of the unknowns

{_calibration_section(s3)}
Two unknowns on which verdicts hang:

{_unknowns_section(s3, logs3, logs4, velocity)}
## Differences

{_differences(claims, m3, s4, logs4)}
## Figures

{figure_links}
"""
    kept.done(atomic_write_text(out / "report.md", text))
    claims_json = json.dumps([c.__dict__ for c in claims], indent=2) + "\n"
    kept.done(atomic_write_text(out / "claims.json", claims_json))
    return text


def main(
    out_dir: str = "out/reproduce", workers: int = 2, claim_robustness: str | None = None
) -> int:
    """`contour reproduce`: the runs on `workers` processes, the figures, the report;
    `claim_robustness` a claim study's JSON whose shares the report then shows. A
    Ctrl-C or SIGTERM says which of them are written (KeptSoFar); the others are as a
    previous reproduction left them."""
    from contour_tracking.diagrams.studies.figures import (
        write_chapter3_figures,
        write_chapter4_figures,
    )

    robustness = json.loads(Path(claim_robustness).read_text()) if claim_robustness else None
    start = time.perf_counter()
    out = Path(out_dir)
    folders = [out / folder for folder, _, _ in RUNS]
    kept = KeptSoFar([*folders, out / "figures", out / "report.md", out / "claims.json"])
    with kept:
        ch3, ch4, velocity = _runs(out, workers, kept)
        wall = ch3[0].wall.geometry()
        with RunFolder(out / "figures", overwrite=True) as staging:  # replaced whole too
            figures = write_chapter3_figures(ch3[1], wall, staging)
            figures += write_chapter4_figures(ch4[1], ch3[1], wall, ch4[0].feedforward, staging)
        kept.done(out / "figures")
        seconds = time.perf_counter() - start
        text = write_report(out, ch3, ch4, velocity, figures, seconds, kept, robustness)
    print(text.split("## Assumed")[0])
    print(f"wrote {out}/report.md, {len(figures)} figures, the runs' folders")
    return 0
