"""Identification from a measured log: the arm's joint friction and damping, the wall's
k and k_b, by equation error with their covariance (docs/model.md §20).

A log is the project's log.npz or log.csv (`contour export`), or a CSV from elsewhere
with a column map (read_column_map: one entry per signal, its column, unit and scale).
It must hold t, q and τ (the applied torque; a command that the motors clamp is not the
applied one), and the contact force F (world frame, on the tool) or its normal
component F_N. Every problem with it is a LogError, one line naming the column or row.
"""

import csv
import math
import re
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import yaml
from pydrake.systems.framework import DiagramBuilder
from scipy.ndimage import minimum_filter1d
from scipy.signal import savgol_filter
from scipy.sparse import csr_matrix

from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.systems.kinematics import tool_tip_position_and_jacobian
from contour_tracking.systems.scara_arm import AddScaraArm


class LogError(ValueError):
    """A measured log that cannot be used: one line, the column or row named."""


# Each signal the identification reads: its columns, and the units it knows → SI factor.
ANGLE = {"rad": 1.0, "deg": math.pi / 180.0}
UNITS = {
    "t": {"s": 1.0, "ms": 1e-3},
    "q1": ANGLE,
    "q2": ANGLE,
    "tau1": {"N·m": 1.0, "N*m": 1.0, "Nm": 1.0},
    "tau2": {"N·m": 1.0, "N*m": 1.0, "Nm": 1.0},
    "Fx": {"N": 1.0},
    "Fy": {"N": 1.0},
    "F_N": {"N": 1.0},
}
REQUIRED = ("t", "q1", "q2", "tau1", "tau2")
# The project's log.csv headers (diagrams/export.py) of each signal.
PROJECT_CSV = {
    "t": "t [s]",
    "q1": "q1 [rad]",
    "q2": "q2 [rad]",
    "tau1": "tau.base [N·m]",
    "tau2": "tau.elbow [N·m]",
    "Fx": "F_measured.x [N]",
    "Fy": "F_measured.y [N]",
}


@dataclass
class MeasuredLog:
    """A log in SI units: t [s] (N,), q [rad] (N, 2), τ [N·m] (N, 2) applied, and the
    contact force on the tool: F [N] (N, 2) world frame, or only F_N [N] (N,)."""

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    F: np.ndarray | None = None
    F_N: np.ndarray | None = None
    # τ of row k held over [t_k, t_k+1) (the project's log, zero-order hold): its mean
    # over the sample's half-periods, (τ_k−1 + τ_k)/2, is taken as τ at t_k. False: τ
    # sampled at t_k.
    held: bool = True


@dataclass(frozen=True)
class ColumnMap:
    """One signal of a foreign CSV: its column's header, the unit, a factor on the
    values before the unit's (encoder counts → rad: scale = 2π/counts, unit rad)."""

    name: str
    column: str
    unit: str
    scale: float = 1.0


def read_column_map(path) -> list[ColumnMap]:
    """A column map file: YAML, a list of {name, column, unit, scale (default 1)}."""
    try:
        entries = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except yaml.YAMLError as error:
        raise LogError(f"{path}: not YAML ({str(error).splitlines()[0]})") from None
    if not isinstance(entries, list):
        raise LogError(f"{path}: expected a list of {{name, column, unit, scale}}")
    maps = []
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or not {"name", "column", "unit"} <= set(entry):
            raise LogError(f"{path}: entry {i + 1} needs name, column and unit")
        if entry["name"] not in UNITS:
            raise LogError(
                f"{path}: entry {i + 1}: unknown signal {entry['name']!r}; known: "
                + ", ".join(UNITS)
            )
        if set(entry) - {"name", "column", "unit", "scale"}:
            extra = sorted(set(entry) - {"name", "column", "unit", "scale"})
            raise LogError(f"{path}: entry {i + 1}: unknown key {extra[0]!r}")
        scale = entry.get("scale", 1.0)
        if not isinstance(scale, int | float) or not math.isfinite(scale) or scale == 0:
            raise LogError(f"{path}: entry {i + 1}: scale {scale!r} is not a non-zero number")
        maps.append(ColumnMap(entry["name"], str(entry["column"]), str(entry["unit"]), scale))
    return maps


def _csv_columns(path) -> dict[str, list[str]]:
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise LogError(f"{path}: empty")
    header, body = rows[0], rows[1:]
    columns = {name: [] for name in header}
    for r, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise LogError(f"{path}: row {r} has {len(row)} fields, the header {len(header)}")
        for name, value in zip(header, row, strict=True):
            columns[name].append(value)
    return columns


def read_measured_log(path, column_map=None) -> MeasuredLog:
    """The log at `path` (log.npz, the project's log.csv, or a CSV with `column_map`, a
    list of ColumnMap), in SI units and checked (check_log)."""
    path = Path(path)
    if not path.is_file():
        raise LogError(f"{path}: no such file")
    if path.suffix == ".npz" and column_map is None:
        try:
            logs = read_log(path)
        except (ValueError, OSError) as error:
            raise LogError(f"{path}: {error}") from None
        return check_log(
            MeasuredLog(logs["t"], logs["q"], logs["tau"], F=logs["F_measured"]), str(path)
        )
    columns = _csv_columns(path)
    if column_map is None:
        column_map = [
            ColumnMap(n, c, c.split("[")[-1].rstrip("]")) for n, c in PROJECT_CSV.items()
        ]
    values = {}
    for entry in column_map:
        if entry.column not in columns:
            raise LogError(f"{path}: no column {entry.column!r} (signal {entry.name})")
        factor = UNITS[entry.name].get(entry.unit)
        if factor is None:
            raise LogError(
                f"{path}: column {entry.column!r}: unit {entry.unit!r} is not known for "
                f"{entry.name}; known: {', '.join(UNITS[entry.name])}"
            )
        raw = columns[entry.column]
        try:
            numbers = np.array([float(v) for v in raw])
        except ValueError:
            bad = next(i for i, v in enumerate(raw) if not _is_float(v))
            raise LogError(
                f"{path}: column {entry.column!r}, row {bad + 2}: {raw[bad]!r} is not a number"
            ) from None
        values[entry.name] = numbers * entry.scale * factor
    for name in REQUIRED:
        if name not in values:
            raise LogError(f"{path}: no column for {name} (the column map names none)")
    has_F = "Fx" in values and "Fy" in values
    log = MeasuredLog(
        values["t"],
        np.column_stack([values["q1"], values["q2"]]),
        np.column_stack([values["tau1"], values["tau2"]]),
        F=np.column_stack([values["Fx"], values["Fy"]]) if has_F else None,
        F_N=values.get("F_N"),
    )
    return check_log(log, str(path), columns={e.name: e.column for e in column_map})


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def check_log(log: MeasuredLog, source: str, columns: dict | None = None) -> MeasuredLog:
    """`log` after its checks: finite values, t strictly increasing; a LogError names the
    first column and row (1 = the first sample) that fails."""
    columns = columns or {}
    signals = {
        "t": log.t,
        "q1": log.q[:, 0],
        "q2": log.q[:, 1],
        "tau1": log.tau[:, 0],
        "tau2": log.tau[:, 1],
    }
    if log.F is not None:
        signals |= {"Fx": log.F[:, 0], "Fy": log.F[:, 1]}
    if log.F_N is not None:
        signals["F_N"] = log.F_N
    for name, values in signals.items():
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            raise LogError(
                f"{source}: column {columns.get(name, name)!r}, row {bad[0] + 1}: "
                f"{values[bad[0]]} (NaN or infinite)"
            )
    steps = np.diff(log.t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0)) + 1
        raise LogError(
            f"{source}: column {columns.get('t', 't')!r}, row {k + 1}: time {log.t[k]} s does "
            f"not increase (row {k}: {log.t[k - 1]} s)"
        )
    return log


# The filter (docs/model.md §20.2): a Savitzky–Golay fit of WINDOW seconds, order ORDER,
# gives q, q̇, q̈ from the sampled q; the same fit, order 0 derivative, smooths both
# sides of each regression. Order 6: its q̇ is within 0.2 % of the true one up to 17 Hz
# (order 4: −0.8 % at 11 Hz, −4 % at 17 Hz), so the press's δ̇ keeps its size and k_b
# its value.
WINDOW = 0.04  # s
ORDER = 6
Z95 = 1.959964  # two-sided 95 % of the normal distribution


@dataclass
class Filter:
    """The Savitzky–Golay fit on a uniform sample period `dt` [s]."""

    dt: float
    window: float = WINDOW
    order: int = ORDER

    @property
    def samples(self) -> int:
        n = int(round(self.window / self.dt)) // 2 * 2 + 1
        return max(n, self.order + 2 + (self.order + 1) % 2)

    def __call__(self, x: np.ndarray, deriv: int = 0) -> np.ndarray:
        # A derivative of x less its mean: the order-6 coefficients sum to zero only to
        # ~1e-6 relative, which an offset like q ≈ 1 rad would turn into a q̈ error.
        if deriv:
            x = x - x.mean(axis=0)
        return savgol_filter(
            x, self.samples, self.order, deriv=deriv, delta=self.dt, axis=0, mode="interp"
        )

    def matrix(self, n: int) -> csr_matrix:
        """The order-0 fit on n samples as the n×n matrix S, self(x) = S x: the responses
        to unit impulses three windows apart, found in one call, each output row taken
        from the impulse nearest it (an impulse moves only the rows within a window)."""
        step = 3 * self.samples
        combs = np.zeros((n, step))
        for j in range(step):
            combs[j::step, j] = 1.0
        response = self(combs)
        i = np.arange(n)[:, None]
        j = np.arange(step)[None, :]
        nearest = np.clip(np.round((i - j) / step).astype(int), 0, (n - 1 - j) // step)
        column = j + step * nearest
        near = np.abs(i - column) <= self.samples
        row = np.broadcast_to(i, near.shape)[near]
        return csr_matrix((response[near], (row, column[near])), shape=(n, n))


def sample_period(log: MeasuredLog, source: str = "log") -> float:
    """The log's sample period [s]; a LogError if it is not uniform to 1 %."""
    steps = np.diff(log.t)
    dt = float(np.median(steps))
    off = np.flatnonzero(np.abs(steps - dt) > 0.01 * dt)
    if off.size:
        k = off[0] + 1
        raise LogError(
            f"{source}: column 't', row {k + 1}: step {steps[k - 1]:.6g} s, the log's is "
            f"{dt:.6g} s (the filter needs uniform samples)"
        )
    return dt


class ArmDynamics:
    """M(q) and C(q, q̇)q̇ of the scenario's arm, from its MultibodyPlant (rotor
    inertias included; no friction, no damping: those are what is fitted)."""

    def __init__(self, arm):
        builder = DiagramBuilder()
        self.plant = AddScaraArm(builder, params=arm)
        self.context = self.plant.CreateDefaultContext()

    def terms(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """M(q)q̈ + C(q, q̇)q̇ [N·m], row by row."""
        out = np.empty_like(q)
        for k in range(q.shape[0]):
            self.plant.SetPositions(self.context, q[k])
            self.plant.SetVelocities(self.context, v[k])
            out[k] = self.plant.CalcMassMatrix(self.context) @ a[k] + self.plant.CalcBiasTerm(
                self.context
            )
        return out


# What can be fitted: the field's name → (scenario path, unit, group).
PARAMETERS = {
    "Fc1": ("friction.Fc1", "N·m", "joint 1"),
    "B1": ("arm.B1", "N·m·s/rad", "joint 1"),
    "Fc2": ("friction.Fc2", "N·m", "joint 2"),
    "B2": ("arm.B2", "N·m·s/rad", "joint 2"),
    "k_wall": ("wall.k_wall", "N/m", "wall"),
    "k_b_wall": ("wall.k_b_wall", "N·s/m", "wall"),
}
GROUPS = {
    "joint 1": ("Fc1", "B1"),
    "joint 2": ("Fc2", "B2"),
    "wall": ("k_wall", "k_b_wall"),
}
ILL_CONDITIONED = 1e3  # the scaled regressor's condition number above which we warn
# Rows with |q̇_j| < SLOW·v_s anywhere in their filter window leave joint j's fit: there
# tanh(q̇/v_s) is steep, and the filter's error in q̇ (a reversal, a stick) is a large
# error in the regressor, which the smoothing then spreads over the window.
SLOW = 20.0


# Fitted by output error (docs/model.md §20.5), entering the model nonlinearly: the
# field's name → (scenario path, unit, group). The bounds are the field's validation
# range (validation_range), or the user's `NAME=LO:HI` within it.
OUTPUT_ERROR = {
    "v_s": ("friction.velocity_scale", "rad/s", "joint friction"),
    "tau_s": ("sensor.time_constant", "s", "force sensor"),
    "n_hc": ("wall.law.exponent", "–", "Hunt–Crossley wall"),
    "k_hc": ("wall.law.stiffness", "N/mⁿ", "Hunt–Crossley wall"),
    "alpha_hc": ("wall.law.damping", "s/m", "Hunt–Crossley wall"),
}
FIELDS = PARAMETERS | OUTPUT_ERROR
FORMS = ("open", "closed")  # --output-error: the logged τ replayed, or the loop closed


def fit_percent(y: np.ndarray, y_hat: np.ndarray) -> float:
    """100·(1 − ‖y − ŷ‖/‖y − ȳ‖), the normalised-RMS fit over the rows with a finite
    ŷ: 100 exact, 0 no better than the mean."""
    kept = np.isfinite(y_hat)  # rows the model covers (an open replay's first start on)
    y, y_hat = y[kept], y_hat[kept]
    return 100.0 * (1.0 - np.linalg.norm(y - y_hat) / np.linalg.norm(y - y.mean()))


def parse_fit(text: str) -> dict[str, tuple[float, float] | None]:
    """`Fc1,B1,v_s=1e-4:1e-2` (or scenario paths, `friction.Fc1`) → each parameter's
    name and the bounds given with it (output error only; None: none given)."""
    paths = {path: name for name, (path, _, _) in FIELDS.items()}
    fit = {}
    for item in (s.strip() for s in text.split(",")):
        field_name, _, bounds = item.partition("=")
        name = paths.get(field_name, field_name)
        if name not in FIELDS:
            raise LogError(f"--fit {item!r}: not fittable; fittable: {', '.join(FIELDS)}")
        if name in fit:
            raise LogError(f"--fit {text!r}: a parameter named twice")
        fit[name] = _bounds(item, name, bounds) if bounds else None
    return fit


def check_form(form: str) -> None:
    if form not in FORMS:
        raise LogError(f"--output-error {form!r}: must be one of {', '.join(FORMS)}")


def checked_fit(scenario, text: str, form: str) -> dict[str, tuple[float, float] | None]:
    """parse_fit of `text`, the --output-error form and each output-error field's
    bounds on `scenario` (output_error_bounds) checked: every error of --fit and
    --output-error before the log is read."""
    check_form(form)
    fit = parse_fit(text)
    for name, given in fit.items():
        if name in OUTPUT_ERROR:
            output_error_bounds(scenario, name, given)
    return fit


def _bounds(item: str, name: str, text: str) -> tuple[float, float]:
    if name not in OUTPUT_ERROR:
        raise LogError(f"--fit {item!r}: bounds are for output error ({', '.join(OUTPUT_ERROR)})")
    try:
        lo, hi = (float(v) for v in text.split(":"))
    except ValueError:
        raise LogError(f"--fit {item!r}: bounds must be LO:HI, two numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise LogError(f"--fit {item!r}: bounds must be finite with LO < HI")
    return lo, hi


def _owner(scenario, name: str):
    """(the dataclass holding `name`'s field, its path, the field); a LogError when the
    scenario's choice has no such field (a SpringDamper wall has no exponent)."""
    *head, leaf = FIELDS[name][0].split(".")
    obj = scenario
    for part in head:
        obj = getattr(obj, part)
    if not hasattr(obj, leaf):
        raise LogError(
            f"--fit {name}: the scenario's {'.'.join(head)} is !{type(obj).__name__}, "
            f"which has no {leaf}"
        )
    return obj, ".".join(head), leaf


def validation_range(scenario, name: str) -> tuple[float, float, list[str]]:
    """The field's range as its dataclass checks it (systems/parameter_checks.py): its
    errors() at ∓1e300 read back ("> 0", ">= 0", "<= b", "in [a, b]"): (lo, hi, the
    allowed texts). An open end is ±inf."""
    owner, head, leaf = _owner(scenario, name)
    lo, hi, allowed = -math.inf, math.inf, []
    for probe in (-1e300, 1e300):
        for error in replace(owner, **{leaf: probe}).errors(head):
            if error.path != f"{head}.{leaf}" or error.allowed in allowed:
                continue
            allowed.append(error.allowed)
            inside = re.fullmatch(r"in \[(\S+), (\S+)\]", error.allowed)
            side = re.fullmatch(r"(>=?|<=) (\S+)", error.allowed)
            if inside:
                lo, hi = float(inside[1]), float(inside[2])
            elif side and side[1] == "<=":
                hi = float(side[2])
            elif side:
                lo = float(side[2])
    return lo, hi, allowed


def output_error_bounds(scenario, name: str, given) -> tuple[float, float]:
    """The bounds of `name`'s fit: `given` (LO, HI) if each end passes the field's own
    check, else its validation range if both ends are finite; a LogError otherwise."""
    owner, head, leaf = _owner(scenario, name)
    lo, hi, allowed = validation_range(scenario, name)
    unit = OUTPUT_ERROR[name][1]
    rule = f"{head}.{leaf} must be {' and '.join(allowed) or 'finite'} {unit}"
    if given is None:
        if math.isinf(lo) or math.isinf(hi):
            raise LogError(
                f"--fit {name}: output error needs bounds, and {rule} (open-ended): give "
                f"{name}=LO:HI"
            )
        return lo, hi
    for end in given:
        if replace(owner, **{leaf: end}).errors(head):
            raise LogError(f"--fit {name}={given[0]:g}:{given[1]:g}: {end:g} is outside; {rule}")
    return given


def scenario_value(scenario, name: str) -> float:
    obj = scenario
    for part in FIELDS[name][0].split("."):
        obj = getattr(obj, part)
    return float(obj)


def _replaced(obj, path: list[str], value):
    head, *rest = path
    return replace(obj, **{head: _replaced(getattr(obj, head), rest, value) if rest else value})


def with_values(scenario, values: dict[str, float]):
    """A copy of `scenario` with the parameters of `values` set."""
    for name, value in values.items():
        scenario = _replaced(scenario, FIELDS[name][0].split("."), float(value))
    return scenario


@dataclass
class Regression:
    """One group's y = Φθ (smoothed both sides), rows used, and the fit."""

    group: str
    names: list[str]
    y: np.ndarray
    Phi: np.ndarray
    fixed: np.ndarray  # the part of y the unfitted parameters explain, already removed
    lags: int  # the residuals' correlation length [samples], for the covariance
    # For the filter's covariance (the wall, filter_covariance): y and Φ pointwise, before
    # the filter (the unfitted part removed), the rows kept and the filter; None: the
    # Newey–West covariance (the joints).
    pointwise: tuple | None = None
    estimate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    covariance: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    condition: float = math.nan
    warnings: list[str] = field(default_factory=list)

    @property
    def prediction(self) -> np.ndarray:
        return self.Phi @ self.estimate + self.fixed

    @property
    def estimator(self) -> str:
        covariance = "Newey–West" if self.pointwise is None else "the filter's covariance"
        return f"equation error, {covariance}"

    @property
    def measured(self) -> np.ndarray:
        return self.y + self.fixed

    def fit_percent(self) -> float:
        return fit_percent(self.measured, self.prediction)


def hac_covariance(Phi: np.ndarray, residuals: np.ndarray, lags: int) -> np.ndarray:
    """(ΦᵀΦ)⁻¹ S (ΦᵀΦ)⁻¹ with S the Newey–West sum of the scores φ_k e_k over `lags`
    (Bartlett weights): residuals correlated over the filter's window."""
    g = Phi * residuals[:, None]
    S = g.T @ g
    for lag in range(1, lags + 1):
        term = g[lag:].T @ g[:-lag]
        S += (1.0 - lag / (lags + 1)) * (term + term.T)
    inverse = np.linalg.inv(Phi.T @ Phi)
    return inverse @ S @ inverse


def filter_covariance(Phi, pointwise, theta, lags: int) -> np.ndarray:
    """The covariance of θ̂ = (ΦᵀΦ)⁻¹Φᵀ P S y, Φ = P S Φ₀ (S the filter's matrix, P the
    rows kept), linear in the pointwise equation error e = y₀ − Φ₀θ: A Γ Aᵀ with A =
    (ΦᵀΦ)⁻¹ΦᵀPS and Γ the autocovariance of e up to `lags` samples, estimated from e
    at θ̂ over the samples the kept rows read (docs/model.md §20.3)."""
    y0, Phi0, rows, smooth = pointwise
    A = (smooth.matrix(y0.size)[rows].T @ (Phi @ np.linalg.inv(Phi.T @ Phi))).T
    read = np.any(A != 0.0, axis=0)
    e = np.where(read, y0 - Phi0 @ theta, 0.0)
    covariance = A @ A.T * (e @ e / read.sum())
    for lag in range(1, lags + 1):
        gamma = e[lag:] @ e[:-lag] / read.sum()  # over all, not the pairs: Γ stays ≥ 0
        term = A[:, lag:] @ A[:, :-lag].T
        covariance += gamma * (term + term.T)
    return covariance


def solve(regression: Regression) -> Regression:
    """Least squares on the column-scaled regressor; covariance from the residuals."""
    Phi, y = regression.Phi, regression.y
    scale = np.linalg.norm(Phi, axis=0)
    if np.any(scale == 0.0):
        dead = [n for n, s in zip(regression.names, scale, strict=True) if s == 0.0]
        raise LogError(f"{regression.group}: {', '.join(dead)} not excited (regressor zero)")
    scaled = Phi / scale
    regression.condition = float(np.linalg.cond(scaled))
    theta = np.linalg.lstsq(scaled, y, rcond=None)[0] / scale
    regression.estimate = theta
    if regression.pointwise is None:
        regression.covariance = hac_covariance(Phi, y - Phi @ theta, regression.lags)
    else:
        regression.covariance = filter_covariance(
            Phi, regression.pointwise, theta, regression.lags
        )
    if regression.condition > ILL_CONDITIONED:
        regression.warnings.append(
            f"{regression.group}: regressor condition number {regression.condition:.3g} > "
            f"{ILL_CONDITIONED:g}: {', '.join(regression.names)} are not separately excited"
        )
    return regression


@dataclass
class Signals:
    """What both regressions read, from the log through the filter."""

    q: np.ndarray
    v: np.ndarray
    a: np.ndarray
    F: np.ndarray  # the contact force on the tool, world frame (0 off the wall)
    depth: np.ndarray  # δ [m] from the raw q
    depth_rate: np.ndarray  # δ̇ = −n·J q̇ [m/s]
    F_N: np.ndarray  # F·n [N]
    contact: np.ndarray  # rows whose whole filter window is in contact (δ > 0)
    J: tuple
    smooth: Filter
    tau: np.ndarray  # the applied τ [N·m]


def signals(log: MeasuredLog, scenario, source: str = "log") -> Signals:
    smooth = Filter(sample_period(log, source))
    if log.t.size < 3 * smooth.samples:
        raise LogError(
            f"{source}: {log.t.size} rows; the fit needs at least {3 * smooth.samples} "
            f"(three windows of the {smooth.window:g} s filter)"
        )
    arm = scenario.arm
    q, v, a = smooth(log.q), smooth(log.q, 1), smooth(log.q, 2)
    (x, y), J = tool_tip_position_and_jacobian(log.q[:, 0], log.q[:, 1], arm.l1, arm.l2)
    frame = scenario.wall.geometry().frame(x, y)
    nx, ny = (np.broadcast_to(c, x.shape) for c in frame.normal)
    depth = np.asarray(frame.penetration, dtype=float)
    vx = J[0][0] * v[:, 0] + J[0][1] * v[:, 1]
    vy = J[1][0] * v[:, 0] + J[1][1] * v[:, 1]
    contact = minimum_filter1d((depth > 0.0).astype(int), smooth.samples) > 0
    if log.F is not None:
        F = log.F.copy()
    elif log.F_N is not None:
        F = log.F_N[:, None] * np.column_stack([nx, ny])
    else:
        F = np.zeros_like(q)
    F[depth <= 0.0] = 0.0  # off the wall the sensor reads only its noise
    F_N = F[:, 0] * nx + F[:, 1] * ny
    tau = log.tau.copy()
    if log.held:
        tau[1:] = 0.5 * (log.tau[1:] + log.tau[:-1])
    return Signals(q, v, a, F, depth, -(vx * nx + vy * ny), F_N, contact, J, smooth, tau)


def _group(
    s: Signals, scenario, group: str, fit: list[str], y, columns, rows, lags: int, pointwise
) -> Regression:
    """y = Σ θ_i φ_i over the group's columns, the unfitted θ at the scenario's value
    moved to the left; both sides smoothed by the same filter, then the `rows` kept;
    `pointwise`: the filter's covariance (filter_covariance) over `lags` samples, else
    Newey–West's."""
    names = [n for n in GROUPS[group] if n in fit]
    fixed = sum(
        (scenario_value(scenario, n) * columns[n] for n in GROUPS[group] if n not in fit),
        np.zeros_like(y),
    )
    smooth = s.smooth
    raw = np.column_stack([columns[n] for n in names])
    Phi = smooth(raw)[rows]
    smoothed_fixed = smooth(fixed)[rows]
    regression = Regression(
        group, names, smooth(y)[rows] - smoothed_fixed, Phi, smoothed_fixed, lags
    )
    if pointwise:
        regression.pointwise = (y - fixed, raw, rows, smooth)
    return regression


def joint_regression(s: Signals, scenario, joint: int, fit: list[str], rigid) -> Regression:
    """Joint `joint` (0, 1), eq. 3.1.1 with F the contact force on the tool:
    τ_j + (J_MᵀF)_j − (M q̈ + C q̇)_j = F_cj·tanh(q̇_j/v_s) + B_j·q̇_j."""
    J, F, v = s.J, s.F, s.v[:, joint]
    JtF = J[0][joint] * F[:, 0] + J[1][joint] * F[:, 1]
    group = f"joint {joint + 1}"
    friction, damping = GROUPS[group]
    columns = {friction: np.tanh(v / scenario.friction.velocity_scale), damping: v}
    y = s.tau[:, joint] + JtF - rigid[:, joint]
    moving = (
        minimum_filter1d(np.abs(v), s.smooth.samples) > SLOW * scenario.friction.velocity_scale
    )
    return _group(s, scenario, group, fit, y, columns, moving, 2 * s.smooth.samples, False)


def wall_regression(s: Signals, scenario, fit: list[str], source: str) -> Regression:
    """The rows in contact: F_N = k·δ + k_b·max(δ̇, 0) (eq. 3.2.15-3.2.17)."""
    rows = s.contact
    if rows.sum() < 3 * s.smooth.samples:
        raise LogError(
            f"{source}: {int(rows.sum())} rows in contact (δ > 0 over the filter's window); "
            f"the wall's fit needs {3 * s.smooth.samples}"
        )
    columns = {"k_wall": s.depth, "k_b_wall": np.maximum(s.depth_rate, 0.0)}
    regression = _group(s, scenario, "wall", fit, s.F_N, columns, rows, s.smooth.samples, True)
    if np.std(s.depth[rows]) < 1e-7:
        regression.warnings.append("wall: the penetration hardly varies; k_wall is not excited")
    return regression


def regressions(log: MeasuredLog, scenario, fit, source: str = "log") -> list:
    """The unsolved Regression of every group with a parameter in `fit` (the rest held
    at the scenario's values)."""
    s = signals(log, scenario, source)
    out = []
    joints = [j for j in (0, 1) if any(n in fit for n in GROUPS[f"joint {j + 1}"])]
    if joints:
        rigid = ArmDynamics(scenario.arm).terms(s.q, s.v, s.a)
        for j in joints:
            out.append(joint_regression(s, scenario, j, fit, rigid))
            if np.max(np.abs(s.v[:, j])) < 10 * scenario.friction.velocity_scale:
                out[-1].warnings.append(f"joint {j + 1}: no motion at this joint")
    if any(n in fit for n in GROUPS["wall"]):
        out.append(wall_regression(s, scenario, fit, source))
    return out


def fit_log(log: MeasuredLog, scenario, fit, source: str = "log") -> list[Regression]:
    """Every group with an equation-error parameter in `fit`, solved."""
    return [solve(r) for r in regressions(log, scenario, fit, source)]


# Output error (docs/model.md §20.5).
SEGMENT = 1.0  # s: the open-loop replay restarts from the log's filtered state this often
DIFF_STEP = 1e-3  # the Jacobian's finite-difference step, relative to each parameter
NUISANCE_STEP = (1e-6, 1e-5)  # rad, rad/s: the steps of a segment's initial q and q̇
OUTPUTS = ("q1", "q2", "F_N")  # the signals compared


def normal_force(scenario, q: np.ndarray, F: np.ndarray) -> np.ndarray:
    """F·n [N], n the contour's outward normal at the tip of q (the force on the tool)."""
    arm = scenario.arm
    (x, y), _ = tool_tip_position_and_jacobian(q[:, 0], q[:, 1], arm.l1, arm.l2)
    nx, ny = scenario.wall.geometry().frame(x, y).normal
    return F[:, 0] * nx + F[:, 1] * ny


def measured_outputs(log: MeasuredLog, scenario) -> np.ndarray:
    """q1, q2, F_N of the log, (N, 3): F_N from F at the logged tip, or as logged."""
    F_N = normal_force(scenario, log.q, log.F) if log.F is not None else log.F_N
    if F_N is None:
        F_N = np.zeros(log.t.size)
    return np.column_stack([log.q, F_N])


def model_scenario(scenario, log: MeasuredLog, form: str):
    """The scenario whose outputs are the model's: no sensor noise, and in the closed
    form a run as long as the log (which starts at the scenario's t = 0)."""
    model = replace(scenario, sensor=replace(scenario.sensor, noise_std=0.0))
    return replace(model, duration=float(log.t[-1])) if form == "closed" else model


def segment_starts(log: MeasuredLog, scenario, s: Signals, segment=SEGMENT) -> dict:
    """Row → (q, q̇, F_measured − bias) every `segment` seconds (None: one segment),
    from the filter (docs/model.md §20.2), the first half a window in, where its fit is
    centred: at the edge its one-sided q̇ was off by up to 1e-2 rad/s on a log at rest.
    fit_output_error corrects each segment's q and q̇ from these."""
    every = log.t.size if segment is None else max(int(round(segment / s.smooth.dt)), 1)
    F = s.smooth(log.F) if log.F is not None else s.smooth(s.F)
    F = F - np.asarray(scenario.sensor.bias)
    first = s.smooth.samples // 2
    return {k: (s.q[k], s.v[k], F[k]) for k in range(first, log.t.size, every)}


def simulated_outputs(log: MeasuredLog, model, form: str, starts=None) -> dict:
    """The model's q (N, 2), F_measured (N, 2), τ (N, 2), F_N (N,) at the log's rows:
    the log's τ replayed open-loop in segments from `starts` (segment_starts), or the
    closed loop simulated from the scenario's start (τ then the loop's own)."""
    from contour_tracking.diagrams.build import replay_torque, simulate

    if form == "open":
        out = replay_torque(model, log.t, log.tau, log.held, starts) | {"tau": log.tau}
    else:
        result = simulate(model)
        if result.diverged is not None:
            raise LogError(f"output error: the closed loop {result.diverged}")
        L = result.logs
        out = {
            key: np.column_stack([np.interp(log.t, L["t"], c) for c in L[key].T])
            for key in ("q", "F_measured", "tau")
        }
    return out | {"F_N": normal_force(model, out["q"], out["F_measured"])}


@dataclass
class OutputErrorFit:
    """The output-error fit of `names`: estimate, covariance (JᵀJ)⁻¹s² and what the
    residuals were normalised by."""

    names: list[str]
    form: str
    estimate: np.ndarray
    covariance: np.ndarray
    scales: np.ndarray  # each of OUTPUTS' noise σ, its residual's weight
    condition: float  # of the column-scaled Jacobian
    evaluations: int  # simulations, the Jacobian's included
    starts: dict  # the open form's segment starts as fitted (segment_starts'); {} closed
    carried: list[str]  # the held parameters whose covariance is in `covariance`
    warnings: list[str] = field(default_factory=list)

    @property
    def group(self) -> str:
        return ", ".join(dict.fromkeys(OUTPUT_ERROR[n][2] for n in self.names))

    @property
    def estimator(self) -> str:
        carried = f", with {', '.join(self.carried)}'s covariance" if self.carried else ""
        return f"output error, {self.form} loop, Jacobian{carried}"


def fit_output_error(
    log: MeasuredLog,
    scenario,
    fit: dict,
    form: str = "open",
    source: str = "log",
    segment=SEGMENT,
    held: list[Regression] = (),
) -> OutputErrorFit:
    """scipy's least_squares on the model's q1, q2, F_N against the log's, each residual
    divided by its output's noise σ; bounds from output_error_bounds, the parameters
    scaled by their starting value; covariance (JᵀJ)⁻¹·s² at the optimum (docs/model.md
    §20.5). The open form restarts every `segment` s (segment_starts), each segment's
    initial q and q̇ corrected by nuisance parameters fitted alongside, not reported.
    `held`: the
    equation-error fits whose estimates the scenario holds; their covariance is carried
    into the output error's through the optimum's sensitivity to them."""
    from scipy.linalg import block_diag
    from scipy.optimize import least_squares

    check_form(form)
    names = [n for n in fit if n in OUTPUT_ERROR]
    p = len(names)
    bounds = np.array([output_error_bounds(scenario, n, fit[n]) for n in names])
    start = np.array([scenario_value(scenario, n) for n in names])
    start = np.clip(start, bounds[:, 0], bounds[:, 1])
    reference = np.where(start > 0, start, bounds.mean(axis=1))
    model = model_scenario(scenario, log, form)
    s = signals(log, scenario, source)
    starts = segment_starts(log, scenario, s, segment) if form == "open" else {}
    keys = sorted(starts)
    joints = log.q.shape[1]
    width = 2 * joints if starts else 0  # a segment's nuisance: δq(0), δq̇(0)
    first = keys[0] if keys else 0  # the rows the model covers: from here on
    y = measured_outputs(log, scenario)[first:]
    # Each residual's segment (ravelled column by column, as `residuals`).
    segment_of = np.tile(np.searchsorted(keys, np.arange(first, log.t.size), "right") - 1, 3)
    evaluations = 0

    def shifted(x) -> dict:
        """The segments' starts corrected by the nuisance in x."""
        shifts = x[p:].reshape(len(keys), width)
        return {
            k: (q + d[:joints], v + d[joints:], F)
            for (k, (q, v, F)), d in zip(((k, starts[k]) for k in keys), shifts, strict=True)
        }

    def simulated(x, moved_held=None):
        nonlocal evaluations
        evaluations += 1
        values = dict(zip(names, x[:p] * reference, strict=True)) | (moved_held or {})
        out = simulated_outputs(log, with_values(model, values), form, shifted(x))
        return np.column_stack([out["q"], out["F_N"]])[first:]

    last = {}  # least_squares asks for the residuals, then the Jacobian, at one x

    def residuals(x, scales):
        if last.get("x") is None or not np.array_equal(last["x"], x):
            last.update(x=x.copy(), out=simulated(x))
        return ((last["out"] - y) / scales).ravel(order="F")

    def jacobian(x, scales):
        """Forward differences: a column per parameter, and one simulation per nuisance
        kind for every segment at once (a segment's start moves only its own rows)."""
        f = residuals(x, scales)
        J = np.zeros((f.size, x.size))
        for i in range(p):
            h = DIFF_STEP * max(1.0, abs(x[i]))
            h = -h if x[i] + h > upper[i] else h
            moved = x.copy()
            moved[i] += h
            J[:, i] = (((simulated(moved) - y) / scales).ravel(order="F") - f) / h
        for j in range(width):
            h = NUISANCE_STEP[j // joints]
            moved = x.copy()
            moved[p + j :: width] += h
            column = (((simulated(moved) - y) / scales).ravel(order="F") - f) / h
            J[np.arange(f.size), p + segment_of * width + j] = column
        return J

    x = np.concatenate([start / reference, np.zeros(len(keys) * width)])
    nuisance = np.full(len(keys) * width, np.inf)
    lower = np.concatenate([bounds[:, 0] / reference, -nuisance])
    upper = np.concatenate([bounds[:, 1] / reference, nuisance])
    # Each output's noise σ: the RMS of the log less its filtered self
    # (docs/model.md §20.2), so each residual counts by its own noise; an output with
    # none (a free-motion log's F_N) kept at a floor and out of s².
    y_all = measured_outputs(log, scenario)
    noise = np.std(y_all - s.smooth(y_all), axis=0)
    scales = np.maximum(noise, 1e-9 * np.std(y, axis=0) + 1e-15)
    result = least_squares(residuals, x, jacobian, bounds=(lower, upper), args=(scales,))
    x, J = result.x, result.jac
    m = np.count_nonzero(np.repeat(noise > 0, y.shape[0]))
    s2 = result.fun @ result.fun / (m - x.size)
    inverse = np.linalg.pinv(J.T @ J)
    covariance = inverse[:p, :p] * s2 * np.outer(reference, reference)
    if held:
        # x̂ moves with the held θ by dx̂/dθ = −(JᵀJ)⁻¹Jᵀ ∂r/∂θ (the optimum's
        # condition Jᵀr = 0): cov += G Σ_θ Gᵀ, Σ_θ block-diagonal over the groups.
        theta = [(n, e) for r in held for n, e in zip(r.names, r.estimate, strict=True)]
        f = residuals(x, scales)
        dr = np.zeros((f.size, len(theta)))
        for i, (n, value) in enumerate(theta):
            h = DIFF_STEP * abs(value) if value != 0 else DIFF_STEP
            moved = ((simulated(x, {n: value + h}) - y) / scales).ravel(order="F")
            dr[:, i] = (moved - f) / h
        G = -(inverse @ J.T @ dr)[:p] * reference[:, None]
        covariance = covariance + G @ block_diag(*(r.covariance for r in held)) @ G.T
    norms = np.linalg.norm(J, axis=0)
    fitted = OutputErrorFit(
        names,
        form,
        x[:p] * reference,
        covariance,
        scales,
        float(np.linalg.cond(J / np.where(norms > 0, norms, 1.0))),
        evaluations,
        shifted(x),
        [n for r in held for n in r.names],
    )
    for n, value, (lo, hi) in zip(names, fitted.estimate, bounds, strict=True):
        if np.isclose(value, lo, rtol=1e-6) or np.isclose(value, hi, rtol=1e-6):
            fitted.warnings.append(f"{n} = {value:.6g} is at its bound [{lo:g}, {hi:g}]")
    if np.any(norms[:p] == 0):
        dead = [n for n, v in zip(names, norms[:p], strict=True) if v == 0]
        fitted.warnings.append(f"output error: {', '.join(dead)} do not move the outputs")
    return fitted
