"""`contour identify`: a log's fit into identified.yaml, identify.md and identify.png, and
the self-test over seeds through the runner (docs/model.md §20).

    contour identify LOG --scenario SCENARIO --fit Fc1,B1,v_s=LO:HI,... [--columns MAP.yaml]
                         [--output-error open|closed] [--validate LOG2] [--out DIR]
    contour identify --self-test SCENARIO [--seeds 20] [--out DIR]

SCENARIO gives the arm, the wall's contour and v_s the log was taken with; the fitted
fields replace its values in identified.yaml. The self-test simulates SCENARIO with the
fitted parameters perturbed by up to ±PERTURBATION (the truth, per seed), 0.5 N of
sensor noise and q quantised to ENCODER_COUNTS a turn, fits the log alone and tabulates
estimate, 95 % interval and truth.
"""

import math
from pathlib import Path

import numpy as np

from contour_tracking.diagrams import identification as idf
from contour_tracking.diagrams.outputs import atomic_write_text
from contour_tracking.diagrams.scenario import load_scenario, scenario_to_yaml
from contour_tracking.diagrams.studies.runner import job, run_jobs

ENCODER_COUNTS = 2**18
SENSOR_NOISE = 0.5  # N
PERTURBATION = 0.2  # relative, uniform
COVERAGE_TARGET = 17  # of 20 seeds


def quantised(q: np.ndarray, counts: int = ENCODER_COUNTS) -> np.ndarray:
    """q [rad] as an encoder of `counts` a turn reads it."""
    step = 2.0 * math.pi / counts
    return np.round(q / step) * step


def _table(regressions, truth: dict | None) -> str:
    rows = [
        "| parameter | estimate | 95 % interval | true | unit | group, condition number "
        "| estimator |"
    ]
    rows.append("|---|---|---|---|---|---|---|")
    for r in regressions:
        for name, value, var in zip(r.names, r.estimate, np.diag(r.covariance), strict=True):
            half = idf.Z95 * math.sqrt(var)
            true = f"{truth[name]:.6g}" if truth else "—"
            unit = idf.FIELDS[name][1]
            rows.append(
                f"| {name} | {value:.6g} | [{value - half:.6g}, {value + half:.6g}] | {true} "
                f"| {unit} | {r.group}, {r.condition:.3g} | {r.estimator} |"
            )
    return "\n".join(rows)


OVERLAY = ("q1", "q2", "F_N", "tau1", "tau2")
UNITS = {"q1": "rad", "q2": "rad", "F_N": "N", "tau1": "N·m", "tau2": "N·m"}


def overlay(log, identified, form: str, source: str, starts=None) -> dict:
    """Measured and simulated q1, q2, F_N, τ1, τ2 of the identified model on `log`:
    name → (measured, simulated). Open form: the log's τ replayed (simulated_outputs)
    from `starts` (the fit's, on its own log; None: segment_starts'),
    and as τ the identified model's inverse dynamics along the log's filtered q
    (eq. 3.1.1: M q̈ + C q̇ + F_c·tanh(q̇/v_s) + B q̇ − J_MᵀF). Closed: the loop's own."""
    s = idf.signals(log, identified, source)
    model = idf.model_scenario(identified, log, form)
    if form == "open" and starts is None:
        starts = idf.segment_starts(log, identified, s)
    out = idf.simulated_outputs(log, model, form, starts)
    tau = out["tau"]
    if form == "open":
        arm, friction = identified.arm, identified.friction
        rigid = idf.ArmDynamics(arm).terms(s.q, s.v, s.a)
        JtF = np.column_stack([s.J[0][j] * s.F[:, 0] + s.J[1][j] * s.F[:, 1] for j in (0, 1)])
        Fc = np.array([getattr(friction, "Fc1", 0.0), getattr(friction, "Fc2", 0.0)])
        v_s = getattr(friction, "velocity_scale", 1.0)
        tau = rigid + Fc * np.tanh(s.v / v_s) + np.array([arm.B1, arm.B2]) * s.v - JtF
    y = idf.measured_outputs(log, identified)
    return {
        "q1": (y[:, 0], out["q"][:, 0]),
        "q2": (y[:, 1], out["q"][:, 1]),
        "F_N": (y[:, 2], out["F_N"]),
        "tau1": (log.tau[:, 0], tau[:, 0]),
        "tau2": (log.tau[:, 1], tau[:, 1]),
    }


def _fit_text(y, y_hat) -> str:
    """fit_percent as text; "—" for a signal that does not vary (no fit to state)."""
    fit = idf.fit_percent(y, y_hat)
    return f"{fit:.1f} %" if np.isfinite(fit) else "— (constant)"


def _figure(t, signals: dict, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(len(signals), 1, figsize=(8, 1.9 * len(signals)), sharex=True)
    for ax, (name, (y, y_hat)) in zip(axes, signals.items(), strict=True):
        ax.plot(t, y, lw=0.8, label="measured")
        ax.plot(t, y_hat, lw=0.8, label="simulated")
        ax.set_ylabel(f"{name} [{UNITS[name]}]")
        ax.set_title(f"fit {_fit_text(y, y_hat)}", fontsize=9, loc="right")
        ax.legend(fontsize=7, loc="upper left")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_folder_scenario(log_path) -> str | None:
    """The scenario.yaml beside a run folder's log.npz (`contour run`), else None."""
    path = Path(log_path)
    beside = path.with_name("scenario.yaml")
    return str(beside) if path.name == "log.npz" and beside.is_file() else None


def identify(
    log_path, scenario_name, fit, out, columns=None, validate=None, output_error="open"
) -> list[str]:
    """Fits the log: equation error for the linear parameters, then output error in the
    `output_error` form for the nonlinear ones, those held at the first's estimates;
    writes OUT/identified.yaml, identify.md, identify.png (the overlay on `validate`, or
    on the log); returns the warnings. `scenario_name` None: the run folder's
    (run_folder_scenario)."""
    idf.check_form(output_error)
    scenario_name = scenario_name or run_folder_scenario(log_path)
    if scenario_name is None:
        raise idf.LogError(
            f"{log_path}: not a run folder's log.npz with its scenario.yaml; give --scenario"
        )
    scenario = load_scenario(scenario_name)
    names = idf.checked_fit(scenario, fit, output_error)
    column_map = idf.read_column_map(columns) if columns else None
    log = idf.read_measured_log(log_path, column_map)
    fits = idf.fit_log(log, scenario, names, str(log_path))
    values = {n: e for r in fits for n, e in zip(r.names, r.estimate, strict=True)}
    identified = idf.with_values(scenario, values)
    starts = None  # the overlay's: the fitted ones on the fit's own log
    if any(n in idf.OUTPUT_ERROR for n in names):
        nonlinear = idf.fit_output_error(
            log, identified, names, output_error, str(log_path), held=fits
        )
        starts = nonlinear.starts if output_error == "open" and not validate else None
        fits.append(nonlinear)
        identified = idf.with_values(
            identified, dict(zip(nonlinear.names, nonlinear.estimate, strict=True))
        )
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "identified.yaml", scenario_to_yaml(identified))
    shown, where = log, str(log_path)
    if validate:
        shown, where = idf.read_measured_log(validate, column_map), validate
    signals = overlay(shown, identified, output_error, where, starts)
    warnings = [w for r in fits for w in r.warnings]
    fit_text = ", ".join(f"{n} {_fit_text(*signals[n])}" for n in OVERLAY)
    text = [
        f"# Identification of {log_path}",
        "",
        "Each group's estimator is in the table's last column (docs/model.md §20): "
        "equation error, least squares, its 95 % interval from the residuals "
        "(Newey–West for the joints, the filter's covariance for the wall); output error, "
        "scipy's least_squares on q1, q2, F_N simulated against the log, its interval "
        "from the Jacobian at the optimum, (JᵀJ)⁻¹s², with the covariance of the "
        "equation-error estimates it holds carried in.",
        "",
        _table(fits, None),
        "",
        f"Fit on {where}, the identified model simulated {output_error}-loop "
        f"(100·(1 − ‖y − ŷ‖/‖y − ȳ‖)): {fit_text}. Overlay: identify.png.",
        "",
        "![measured against simulated](identify.png)",
        "",
        *(f"- warning: {w}" for w in warnings),
    ]
    atomic_write_text(out / "identify.md", "\n".join(text) + "\n")
    _figure(shown.t, signals, out / "identify.png", f"{where}: measured against the model")
    return warnings


def truth_overrides(scenario, names, seed: int) -> dict[str, float]:
    """The seed's true parameters: each nominal one times 1 ± PERTURBATION (uniform)."""
    rng = np.random.default_rng(seed)
    return {
        n: idf.scenario_value(scenario, n) * (1 + PERTURBATION * rng.uniform(-1, 1)) for n in names
    }


def self_test_row(scenario, names: tuple) -> dict:
    """One seed in a worker: simulate the true scenario, fit its noisy log."""
    from contour_tracking.diagrams.build import simulate

    result = simulate(scenario)
    if result.diverged is not None:
        return {"status": "failed", "message": str(result.diverged)}
    L = result.logs
    log = idf.MeasuredLog(L["t"], quantised(L["q"]), L["tau"], F=L["F_measured"])
    row = {"status": "ok", "message": ""}
    for r in idf.fit_log(log, scenario, list(names)):
        for n, value, var in zip(r.names, r.estimate, np.diag(r.covariance), strict=True):
            row[f"{n}_estimate"] = value
            row[f"{n}_sd"] = math.sqrt(var)
            row[f"{n}_true"] = idf.scenario_value(scenario, n)
            row[f"{r.group}_condition"] = r.condition
    return row


def self_test(scenario_name, out, seeds: int = 20, workers: int = 1, **options) -> list[dict]:
    """The self-test's rows, one per seed, through the runner (OUT/results.csv)."""
    scenario = load_scenario(scenario_name)
    names = tuple(idf.PARAMETERS)
    jobs = []
    for seed in range(seeds):
        truth = truth_overrides(scenario, names, seed)
        overrides = [f"{idf.PARAMETERS[n][0]}={v!r}" for n, v in truth.items()]
        overrides += [f"sensor.noise_std={SENSOR_NOISE}", f"sensor.seed={seed}"]
        jobs.append(job({"seed": seed}, (scenario_name, overrides), args=(names,)))
    columns = [f"{n}_{s}" for n in names for s in ("estimate", "sd", "true")]
    columns += [f"{g}_condition" for g in idf.GROUPS]
    outcome = run_jobs(
        jobs, out, worker=self_test_row, columns=columns, workers=workers, **options
    )
    outcome.require_no_failures()
    return outcome.rows


def summary(rows: list[dict]) -> str:
    """identify.md of the self-test: per parameter the worst error, the coverage of the
    95 % intervals, and the spread of the estimates against the mean stated σ."""
    lines = [
        f"# Self-test: {len(rows)} seeds",
        "",
        "| parameter | max |error| | mean error | 95 % covers truth | spread / mean σ |",
        "|---|---|---|---|---|",
    ]
    for n in idf.PARAMETERS:
        error = np.array([r[f"{n}_estimate"] / r[f"{n}_true"] - 1 for r in rows])
        sd = np.array([r[f"{n}_sd"] / r[f"{n}_true"] for r in rows])
        covered = int(np.sum(np.abs(error) <= idf.Z95 * sd))
        lines.append(
            f"| {n} | {100 * np.max(np.abs(error)):.2f} % | {100 * error.mean():+.2f} % "
            f"| {covered}/{len(rows)} | {np.std(error) / np.mean(sd):.2f} |"
        )
    cond = {g: np.mean([r[f"{g}_condition"] for r in rows]) for g in idf.GROUPS}
    lines += ["", "Condition numbers (column-scaled regressor): "]
    lines[-1] += ", ".join(f"{g} {c:.3g}" for g, c in cond.items())
    lines += ["", "σ: Newey–West (joints), the filter's covariance (wall), docs/model.md §20.3."]
    return "\n".join(lines) + "\n"
