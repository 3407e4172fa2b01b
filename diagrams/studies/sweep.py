"""Parameter sweeps: many runs of one scenario over a grid or a random sample of fields.

A sweep file (YAML, e.g. `sweeps/fuzzy_advantage.yaml`) names a scenario, overrides
common to every run, the variants to compare (each a list of overrides), and either a
`grid` (field path → values; every combination) or a `random` sample (field path →
[low, high]; `samples` points from `seed`, log-uniform for the fields in `log_scale`):

    scenario: thesis_ch4
    common: ["duration=10"]
    variants:
      constant: ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"]
      fuzzy: ["feedforward=!FuzzyTunerParameters {}"]
    grid:
      wall.k_wall: [1e4, 1e5, 1e6]
      friction.Fc1: [0, 0.5, 2]
    plot: {x: wall.k_wall, y: "force_error_rms [N]", log_x: true}

`slices` (optional, with `grid`) keeps of the grid only the points that leave the first
value of every field outside one slice's fields: `slices: [[a, b], [c]]` runs the a × b
plane and the c axis, each with the other fields at their first values.

`controllers` (optional) names controllers as a benchmark suite does (diagrams/
controllers.yaml's tuned gains, or the registry's defaults): each runs every variant,
as the variant `<controller>-<variant>` (or `<controller>` without variants), its
overrides the controller's, then the variant's.

A run is one variant at one point; its overrides are `common`, then the variant's, then
the point's (so a point can set a field the variant also sets). It is a runner Job
(diagrams/studies/runner.py) labelled by the variant and the point's values: the runner
runs what OUT/results.csv lacks on crash-isolated processes or Dask, one row of
diagrams.metrics.ROW per run, and this module draws OUT/sweep.png from the table.
"""

import itertools
import math
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from contour_tracking.diagrams.metrics import ROW, WALL_TIME
from contour_tracking.diagrams.outputs import plain_name
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.benchmark import known_controllers
from contour_tracking.diagrams.studies.results_table import RESULTS, RUN_TIME
from contour_tracking.diagrams.studies.runner import (
    MAX_RUNS,
    SIMULATION_ROW,
    Job,
    Outcome,
    after_the_runs,
    job,
    run_jobs,
    simulation_row,
)
from contour_tracking.diagrams.typed_yaml import read_text, typed_from_yaml

FIGURE = "sweep.png"
SWEEP_COPY = "sweep.yaml"
METRICS = (*SIMULATION_ROW, RUN_TIME)  # what plot.y may show

FIELD_LABELS = {
    "wall.k_wall": ("wall stiffness k_wall", "N/m"),
    "wall.k_b_wall": ("wall damping k_b_wall", "N·s/m"),
    "friction.Fc1": ("base-joint Coulomb friction Fc1", "N·m"),
    "friction.Fc2": ("elbow Coulomb friction Fc2", "N·m"),
    "friction.velocity_scale": ("friction velocity scale", "rad/s"),
    "references.normal_force": ("force reference", "N"),
    "references.cruise_speed": ("reference speed", "m/s"),
    "references.distance": ("distance along the wall", "m"),
    "duration": ("duration", "s"),
    "wall.contour.fillet_radius": ("fillet radius", "m"),
    "wall.contour.amplitude": ("ripple amplitude", "m"),
    "wall.contour.radius": ("circle radius", "m"),
    "wall.friction_coefficient": ("contact friction μ", None),
    "loop.delay_samples": ("computation delay d", "samples"),
    "loop.actuator_bandwidth": ("actuator bandwidth f_c (0 = ideal)", "Hz"),
    "loop.encoder_counts": ("encoder counts N (0 = exact)", "counts/rev"),
}
METRIC_LABELS = {
    **{c.name: c.meaning for c in ROW},
    WALL_TIME: "simulation wall time",
    RUN_TIME: "run time in the worker",
}


@dataclass
class PlotSpec:
    """What sweep.png shows: `y` (a metric column) against `x` (a swept field)."""

    x: str = ""  # a swept field; default: the first one
    y: str = "force_error_rms [N]"  # one of METRICS
    log_x: bool = False
    log_y: bool = False


@dataclass
class Sweep:
    """A sweep file. Exactly one of `grid` and `random` is given."""

    scenario: str = ""  # a scenario name (e.g. thesis_ch4) or a YAML file
    common: list[str] = field(default_factory=list)  # overrides for every run
    variants: dict[str, list[str]] = field(default_factory=dict)  # name → overrides
    controllers: list[str] = field(default_factory=list)  # each runs every variant
    grid: dict[str, list[float]] = field(default_factory=dict)  # field → values
    random: dict[str, list[float]] = field(default_factory=dict)  # field → [low, high]
    slices: list[list[str]] = field(default_factory=list)  # grid fields varied together
    samples: int = 0  # random points (each run for every variant)
    seed: int = 0
    log_scale: list[str] = field(default_factory=list)  # random fields sampled log-uniformly
    plot: PlotSpec = field(default_factory=PlotSpec)


class SweepError(ScenarioError):
    """A sweep that cannot be run, with the file and the offending field in the message."""


# ---------------------------------------------------------------------------------------
# The sweep file


def _check_meaning(sweep: Sweep) -> None:
    """What the types cannot say: one of grid/random, ranges, the plot's fields."""
    if not sweep.scenario:
        raise SweepError("scenario: missing; a scenario name (e.g. thesis_ch4) or a YAML file")
    if bool(sweep.grid) == bool(sweep.random):
        raise SweepError("grid, random: give exactly one of them")
    for name, values in sweep.grid.items():
        if not values:
            raise SweepError(f"grid.{name}: no values")
        texts = [value_text(v) for v in values]
        repeated = sorted({t for t in texts if texts.count(t) > 1})
        if repeated:
            raise SweepError(f"grid.{name}: repeated value(s) {', '.join(repeated)}")
    for name, bounds in sweep.random.items():
        if len(bounds) != 2 or not bounds[0] < bounds[1]:
            raise SweepError(f"random.{name}: expected [low, high] with low < high, got {bounds}")
        if name in sweep.log_scale and bounds[0] <= 0:
            raise SweepError(f"random.{name}: log_scale needs low > 0, got {bounds[0]}")
    if sweep.random and sweep.samples < 1:
        raise SweepError(f"samples: a random sweep needs samples >= 1, got {sweep.samples}")
    for i, names in enumerate(sweep.slices):
        if not sweep.grid:
            raise SweepError("slices: only a grid has slices")
        wrong = [name for name in names if name not in sweep.grid]
        if wrong or not names:
            raise SweepError(f"slices[{i}]: {wrong or 'no fields'}: not fields of `grid`")
    points = _grid_count(sweep) if sweep.grid else sweep.samples
    known = known_controllers()
    unknown = [c for c in sweep.controllers if c not in known]
    if unknown:
        raise SweepError(f"controllers: unknown {', '.join(unknown)}; known: {', '.join(known)}")
    variants = max(len(sweep.variants), 1) * max(len(sweep.controllers), 1)
    runs = points * variants
    if runs > MAX_RUNS:  # counted, not listed: nothing is allocated for a refused sweep
        raise SweepError(
            f"{'grid' if sweep.grid else 'samples'}: {runs} runs ({points} points × "
            f"{variants} variants); a sweep holds at most {MAX_RUNS}"
        )
    for i, name in enumerate(sweep.log_scale):
        if name not in sweep.random:
            raise SweepError(f"log_scale[{i}]: {name!r} is not a field of `random`")
    fields = swept_fields(sweep)
    if sweep.plot.x and sweep.plot.x not in fields:
        raise SweepError(f"plot.x: {sweep.plot.x!r} is not swept; swept: {', '.join(fields)}")
    if sweep.plot.y not in METRICS:
        raise SweepError(f"plot.y: {sweep.plot.y!r} is not a metric; one of {', '.join(METRICS)}")
    for where, names in (("variants", sweep.variants), ("controllers", sweep.controllers)):
        seen: dict[str, str] = {}
        for name in names:  # labels in results.csv and the figure's legend
            plain_name(name, where, SweepError, seen)


def check_scenarios(sweep: Sweep) -> None:
    """Load the scenario with `common`, each variant and each swept field at its first
    value, so that a misspelt path fails now, naming where it is, not in every run."""

    def load(overrides, where):
        try:
            load_scenario(sweep.scenario, overrides)
        except ScenarioError as error:
            raise SweepError(f"{where}: {error}") from None

    load(sweep.common, "common" if sweep.common else "scenario")
    first = {name: values[0] for name, values in (sweep.grid or sweep.random).items()}
    kind = "grid" if sweep.grid else "random"
    for variant, overrides in sweep_variants(sweep).items():
        base = [*sweep.common, *overrides]
        load(base, f"variants.{variant}")
        for name, value in first.items():
            load([*base, f"{name}={value_text(value)}"], f"{kind}.{name} (variant {variant})")


def sweep_from_yaml(text: str, source: str = "sweep") -> Sweep:
    """A Sweep from YAML text; errors name `source` and the field (the same schema check
    as scenario files, then the sweep's own rules)."""
    try:
        sweep = typed_from_yaml(text, Sweep, source)
    except ScenarioError as error:
        raise SweepError(str(error)) from None
    try:
        _check_meaning(sweep)
    except SweepError as error:
        raise SweepError(f"{source}: {error}") from None
    return sweep


def load_sweep(path: str | Path, check: bool = True) -> Sweep:
    """The sweep file at `path`; a relative scenario path is taken from the file's folder.

    With `check`, also loads the scenario with each variant and swept field once
    (check_scenarios), so a wrong field path is reported before anything runs.
    """
    path = Path(path)
    if not path.is_file():
        raise SweepError(f"sweep file {str(path)!r} does not exist")
    sweep = sweep_from_yaml(read_text(path), source=str(path))
    beside = path.parent / sweep.scenario
    if Path(sweep.scenario).suffix and not Path(sweep.scenario).is_absolute() and beside.is_file():
        sweep.scenario = str(beside.resolve())
    if check:
        try:
            check_scenarios(sweep)
        except SweepError as error:
            raise SweepError(f"{path}: {error}") from None
    return sweep


# ---------------------------------------------------------------------------------------
# Runs


def value_text(value: float) -> str:
    """A swept number as override text: integral values as integers (so int fields such
    as start.elbow_sign accept them), others with every digit (repr)."""
    value = float(value)
    if value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return repr(value)


def swept_fields(sweep: Sweep) -> list[str]:
    return list(sweep.grid or sweep.random)


def sweep_variants(sweep: Sweep) -> dict[str, list[str]]:
    """The variants every point runs: each controller's under each variant, or the
    variants (`default`, no overrides, when there are none)."""
    if not sweep.controllers:
        return dict(sweep.variants) or {"default": []}
    known = known_controllers()
    return {
        "-".join([controller, *([variant] if variant else [])]): [*known[controller], *extra]
        for controller in sweep.controllers
        for variant, extra in (sweep.variants or {"": []}).items()
    }


def _varied_sets(sweep: Sweep) -> set[frozenset[str]]:
    """The sets of fields a sliced grid's points may take off their first values."""
    return {
        frozenset(chosen)
        for names in sweep.slices
        for size in range(len(names) + 1)
        for chosen in itertools.combinations(names, size)
    }


def _grid_count(sweep: Sweep) -> int:
    """The grid's points, counted without listing them."""
    if not sweep.slices:
        return math.prod(len(v) for v in sweep.grid.values())
    return sum(math.prod(len(sweep.grid[f]) - 1 for f in off) for off in _varied_sets(sweep))


def points(sweep: Sweep) -> list[dict[str, float]]:
    """The grid's combinations (last field fastest; with `slices`, those off the first
    values within one slice), or the random sample from `seed`."""
    if sweep.grid:
        names = list(sweep.grid)
        combinations = (
            dict(zip(names, values, strict=True))
            for values in itertools.product(*sweep.grid.values())
        )
        if not sweep.slices:
            return list(combinations)
        allowed = _varied_sets(sweep)
        return [
            point
            for point in combinations
            if frozenset(f for f in names if point[f] != sweep.grid[f][0]) in allowed
        ]
    rng = np.random.default_rng(sweep.seed)
    unit = rng.random((sweep.samples, len(sweep.random)))
    out = []
    for row in unit:
        point = {}
        for u, (name, (low, high)) in zip(row, sweep.random.items(), strict=True):
            if name in sweep.log_scale:
                point[name] = math.exp(math.log(low) + u * (math.log(high) - math.log(low)))
            else:
                point[name] = low + u * (high - low)
        out.append(point)
    return out


def plan_runs(sweep: Sweep) -> list[Job]:
    """Every run, point by point, each point for every variant in turn."""
    runs = []
    for point in points(sweep):
        texts = {name: value_text(v) for name, v in point.items()}
        for variant, overrides in sweep_variants(sweep).items():
            full = [*sweep.common, *overrides, *(f"{name}={text}" for name, text in texts.items())]
            runs.append(job({"variant": variant, **texts}, (sweep.scenario, full)))
    return runs


def run_sweep(
    sweep: Sweep,
    out_dir: str | Path,
    *,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
    worker=simulation_row,
    progress: bool = True,
    plot: bool = True,
    copies: dict[str, str] | None = None,
) -> Outcome:
    """Runs what OUT/results.csv lacks of `sweep` (runner.run_jobs, whose arguments these
    are), then draws OUT/sweep.png from the table."""
    out = Path(out_dir)
    outcome = run_jobs(
        plan_runs(sweep),
        out,
        worker=worker,
        workers=workers,
        scheduler=scheduler,
        retry_failed=retry_failed,
        progress=progress,
        copies=copies,
    )
    if plot and outcome.rows:
        with after_the_runs(outcome.path, len(outcome.rows), [out / FIGURE]) as kept:
            kept.done(write_plot(outcome.rows, sweep, out / FIGURE))
    return outcome


# ---------------------------------------------------------------------------------------
# The figure


def _label(name: str) -> str:
    if name in METRIC_LABELS:  # its name carries its unit
        return f"{METRIC_LABELS[name]} ({name})"
    text, unit = FIELD_LABELS.get(name, (name, None))
    return f"{text} ({name})" + (f" [{unit}]" if unit else "")


def _value_label(name: str, value: str) -> str:
    unit = FIELD_LABELS.get(name, (None, None))[1]
    return f"{name} = {value}" + (f" {unit}" if unit else "")


def _number(value) -> float:
    return float(value) if value not in ("", None) else math.nan


def plot_figure(rows: list[dict], sweep: Sweep):
    """`plot.y` against `plot.x` from results rows: one line per variant, one panel per
    combination of the other swept fields that take more than one value (a random
    sweep: one scatter panel). Runs not "ok" break the line and are marked × at the
    panel's foot."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.transforms import blended_transform_factory

    fields = swept_fields(sweep)
    x_name, y_name = sweep.plot.x or fields[0], sweep.plot.y
    variants = list(sweep_variants(sweep))
    others = [f for f in fields if f != x_name and len({r[f] for r in rows}) > 1]
    if sweep.random:
        others = []
    groups = sorted(
        {tuple(r[f] for f in others) for r in rows}, key=lambda g: [float(v) for v in g]
    )
    groups = groups or [()]
    ncols = min(len(groups), 3)
    nrows = math.ceil(len(groups) / ncols)
    width = max(4.2 * ncols + 0.6, 6.4)  # in
    figure = Figure(figsize=(width, 3.6 * nrows + 0.8), dpi=110)
    FigureCanvasAgg(figure)
    axes = figure.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    colors = {v: f"C{i}" for i, v in enumerate(variants)}
    for ax, group in zip(axes.flat, groups, strict=False):
        in_group = [r for r in rows if tuple(r[f] for f in others) == group]
        foot = blended_transform_factory(ax.transData, ax.transAxes)
        for variant in variants:
            mine = sorted(
                (r for r in in_group if r["variant"] == variant), key=lambda r: float(r[x_name])
            )
            x = np.array([float(r[x_name]) for r in mine])
            y = np.array([_number(r[y_name]) if r["status"] == "ok" else math.nan for r in mine])
            style = {"linestyle": "none"} if sweep.random else {"linestyle": "-"}
            ax.plot(x, y, marker="o", markersize=4, color=colors[variant], label=variant, **style)
            bad = [float(r[x_name]) for r in mine if r["status"] != "ok"]
            if bad:
                ax.plot(
                    bad,
                    [0.03] * len(bad),
                    "x",
                    color=colors[variant],
                    transform=foot,
                    markersize=8,
                    label=f"{variant}: not ok (see status)",
                )
        if others:
            ax.set_title(
                ", ".join(_value_label(f, v) for f, v in zip(others, group, strict=True)),
                fontsize=9,
            )
        ax.grid(True, alpha=0.3)
        if sweep.plot.log_x or x_name in sweep.log_scale:
            ax.set_xscale("log")
        if sweep.plot.log_y:
            ax.set_yscale("log")
    for ax in axes.flat[len(groups) :]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel(_label(x_name))
    for ax in axes[:, 0]:
        ax.set_ylabel(_label(y_name))
    axes.flat[0].legend(fontsize=8)
    n_bad = sum(r["status"] != "ok" for r in rows)
    title = (
        f"{METRIC_LABELS[y_name]} vs {x_name}: {Path(sweep.scenario).stem}, "
        f"{len(rows)} runs" + (f", {n_bad} not ok (×)" if n_bad else "")
    )
    fixed = [f for f in fields if f != x_name and f not in others and not sweep.random]
    if fixed:
        title += "; " + ", ".join(_value_label(f, rows[0][f]) for f in fixed)
    figure.suptitle(textwrap.fill(title, width=int(11 * width)), fontsize=10)
    figure.tight_layout()
    return figure


def write_plot(rows: list[dict], sweep: Sweep, path: Path) -> Path | None:
    """sweep.png from the rows (None when there are none)."""
    from contour_tracking.diagrams.outputs import atomic_write

    if not rows:
        return None
    figure = plot_figure(rows, sweep)
    return atomic_write(path, lambda tmp: figure.savefig(tmp, format="png"))


# ---------------------------------------------------------------------------------------
# Command line (diagrams/cli.py: `contour sweep`)


def main(
    sweep_file: str,
    out_dir: str | None = None,
    workers: int = 2,
    scheduler: str | None = None,
    retry_failed: bool = False,
) -> int:
    """`contour sweep FILE`: writes OUT/results.csv, sweep.png and sweep.yaml (the file's
    copy, written once the runner's checks pass); prints the summary. Exit 0 when every
    run has a row, whatever its status."""
    sweep = load_sweep(sweep_file)
    out = Path(out_dir or Path("out") / Path(sweep_file).stem)
    outcome = run_sweep(
        sweep,
        out,
        workers=workers,
        scheduler=scheduler,
        retry_failed=retry_failed,
        copies={SWEEP_COPY: read_text(sweep_file)},
    )
    print(outcome.text())
    print(f"  wrote {out}/{RESULTS}, {FIGURE}")
    return 0
