"""Logs → the thesis's figures (chapter 3: 3.2.1-3.2.5; chapter 4: 4.1-4.10).

Each `*_figure` function takes logs as returned by `diagrams.build.simulate` (a dict of
numpy arrays sampled every 2 ms, see `_logs_as_arrays` there) and returns a matplotlib
`Figure`. Given a thesis figure number it is titled "Figure N: <thesis caption>"; given
None (a scenario other than the thesis's) it gets a plain descriptive title. Where the
thesis states a number for what one of its figures shows, that figure of a thesis run
(one given a figure number) shades it as a band: the normal force within FORCE_BAND,
the tangential position within ±ERROR_BAND of its reference (claims.py's band). A run
of another scenario shows no band and no thesis number.

`write_run_figures(logs, scenario, out_dir, fmt)` writes the figures that fit one run:
the chapter-3 set for constant (or no) feedforward gains, the chapter-4 set for a run
with the fuzzy tuner (its logs hold `gamma`); thesis numbers only for the thesis's
scenario (`is_thesis_scenario`); the contour figures (`write_contour_figures`) on a
wall other than the thesis's. `write_chapter4_figures` adds the constant-vs-fuzzy
comparisons (4.9-4.10) for `contour reproduce`. Files are named by thesis figure
number whatever the title says, so a folder's names do not depend on its scenario; the
extension is the format (FORMATS).

Figures are made with `matplotlib.figure.Figure` on an Agg canvas, not through pyplot:
nothing needs a screen, importing this module does not change the caller's backend, and
no figure is kept in pyplot's global registry (a figure is freed as soon as it is no
longer referenced, so writing many of them does not grow memory).
"""

import math
import textwrap
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from contour_tracking.diagrams import log_schema
from contour_tracking.diagrams.metrics import (
    TRANSIENT,
    contact_events,
    first_contact_time,
    statistics_start,
)
from contour_tracking.diagrams.outputs import atomic_write
from contour_tracking.diagrams.scenario import Scenario, scenario_from_yaml
from contour_tracking.diagrams.studies.claims import ERROR_BAND, FORCE_BAND
from contour_tracking.systems.contour import ContourGeometry, LineGeometry, as_surface
from contour_tracking.systems.fuzzy_tuner import (
    FuzzyTunerParameters,
    MembershipCorners,
    fuzzy_gain_change,
    mu_big,
    mu_small,
)
from contour_tracking.systems.references import ReferenceParameters
from contour_tracking.systems.wall_line import WallLine

DPI = 110
SINGLE = (7.0, 4.2)  # in, one panel
DOUBLE = (7.0, 6.4)  # in, two stacked panels
TITLE_WIDTH = 75  # characters per title line
FORMATS = ("png", "svg", "pdf")  # what the writers can write (`fmt`), by extension

# The thesis's captions, by figure number (chapter 3 section 3.2, chapter 4).
CAPTIONS = {
    "3.2.1": "Wall and end effector positions",
    "3.2.2": "Actual and reference normal force: actual concrete, reference dashed line",
    "3.2.3": "Actual and reference y-axis position; actual concrete and reference dashed line",
    "3.2.4": "Time dependent shoulder and elbow positions",
    "3.2.5": "Time dependent shoulder and elbow torques",
    "4.1": "Trapezoid functions for Γ",
    "4.2": "Trapezoid functions for E",
    "4.3": "Wall and end effector positions",
    "4.4": (
        "Actual and reference y-axis positions (top); actual and reference normal force (bottom)"
    ),
    "4.5": "Shoulder and elbow positions in polar coordinates",
    "4.6": "Shoulder torque (top) and chattering (bottom)",
    "4.7": "Elbow torque (top) and chattering (bottom)",
    "4.8": "Feedforward gain parameters",
    "4.9": "Error of y-axis positions for two simulations",
    "4.10": "Error of normal force for two simulations",
}

JOINTS = ("shoulder", "elbow")
TIME_LABEL = "time t [s]"

# The thesis's bands (claims.py), shaded on the figures of what they bound.
FORCE_BAND_LABEL = f"thesis band {FORCE_BAND[0]:g}–{FORCE_BAND[1]:g} N"
ERROR_BAND_LABEL = f"thesis band ±{ERROR_BAND:g} m"
BAND_STYLE = {"color": "C2", "alpha": 0.18, "linewidth": 0, "zorder": 0}

# quantity of the error comparison → (thesis figure, error of the logs, y-axis label,
# the thesis's band of that error or None, plain title)
ERRORS = {
    # e_s = s_ref − s along the contour: the y error on the thesis wall, where s = y.
    "y": (
        "4.9",
        lambda logs: logs["e_s"],
        "tangential error s_ref − s [m]",
        (-ERROR_BAND, ERROR_BAND),
        "Tangential error, constant gains and fuzzy tuning",
    ),
    "force": (
        "4.10",
        lambda logs: logs["F_ref"] - logs["F_N"],
        "force error F_ref − F_N [N]",
        None,  # the thesis bounds F_N, not its error
        "Normal force error, constant gains and fuzzy tuning",
    ),
}
DIFFERENCE_LABEL = "fuzzy − constant"

# A line of a time series: (values, legend label, matplotlib line style).
Line = tuple[np.ndarray, str, str]


def _thesis_title(number, plain: str) -> str:
    """ "Figure N: <thesis caption>" (the caption `plain` for a number the thesis lacks),
    or `plain` alone for number None: a run of a scenario other than the thesis's."""
    if number is None:
        return plain
    return f"Figure {number}: {CAPTIONS.get(str(number), plain)}"


def _new_figure(title: str, rows: int = 1, size=SINGLE, sharex: bool = True):
    """A titled figure on an Agg canvas with `rows` stacked axes (sharing their x axis
    unless sharex is False)."""
    figure = Figure(figsize=size, dpi=DPI, layout="constrained")  # savefig uses this dpi
    FigureCanvasAgg(figure)
    axes = figure.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    figure.suptitle("\n".join(textwrap.wrap(title, TITLE_WIDTH)), fontsize=11)
    return figure, axes


def _plot_time_series(ax, t: np.ndarray, lines: Sequence[Line], ylabel: str) -> None:
    """Lines over time t [s] on ax, with labels, a grid and a legend if more than one."""
    for values, label, style in lines:
        ax.plot(t, values, style, label=label, linewidth=1.2)
    ax.set_xlabel(TIME_LABEL)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    if len(lines) > 1:
        ax.legend(loc="best")


def _with_reference(actual: np.ndarray, reference: np.ndarray) -> list[Line]:
    """The thesis's convention: actual solid, reference dashed."""
    return [(actual, "actual", "-"), (reference, "reference", "--")]


def _joint_lines(values: np.ndarray, symbol: str) -> list[Line]:
    """One line per joint of an n×2 array: symbol₁ shoulder, symbol₂ elbow."""
    return [(values[:, i], f"{symbol}{i + 1} ({name})", "-") for i, name in enumerate(JOINTS)]


def _force_band(ax) -> tuple[float, float]:
    """Shades the thesis's normal-force band on ax (legend entry included); returns it,
    for _focus_after_transient's `include`."""
    ax.axhspan(*FORCE_BAND, label=FORCE_BAND_LABEL, **BAND_STYLE)
    ax.legend(loc="best")
    return FORCE_BAND


def _tangential_band(ax, x=None, centre=None) -> tuple[float, float]:
    """Shades ±ERROR_BAND around `centre` (values at x: a moving reference), or around 0
    for an error (centre None); returns the band around 0."""
    if centre is None:
        ax.axhspan(-ERROR_BAND, ERROR_BAND, label=ERROR_BAND_LABEL, **BAND_STYLE)
    else:
        ax.fill_between(
            x, centre - ERROR_BAND, centre + ERROR_BAND, label=ERROR_BAND_LABEL, **BAND_STYLE
        )
    ax.legend(loc="best")
    return (-ERROR_BAND, ERROR_BAND)


# --- chapter 3 and 4 time series ---

# The tip's position along the wall: s, the arc length of its closest contour point (on
# the thesis wall x = 0.5 m, s is y, as the thesis plots it).
S_LABEL = "position along the wall s (y on the thesis wall) [m]"


def path_figure(logs: dict, wall: ContourGeometry | WallLine, number=None) -> Figure:
    """Wall and tool-tip path in x–y (thesis 3.2.1, 4.3), with an inset on the contact.

    The wall (any contour) is drawn over the arc length the path covers; the inset zooms
    on the samples in contact (F_N > 0), where the path lies within millimetres of it.
    """
    figure, (ax,) = _new_figure(_thesis_title(number, "Wall and tool-tip path"))
    x, y = logs["x"], logs["y"]
    wall = _wall_points(wall, x, y)
    _draw_path(ax, wall, x, y)
    ax.set_xlabel(log_schema.label("x"))
    ax.set_ylabel(log_schema.label("y"))
    ax.legend(loc="center left")
    contact = logs["F_N"] > 0.0
    if contact.any():
        inset = ax.inset_axes([0.3, 0.42, 0.4, 0.52])  # clear of the legend
        _draw_path(inset, wall, x, y)
        inset.set_xlim(*_padded(x[contact]))
        inset.set_ylim(*_padded(y[contact]))
        inset.tick_params(labelsize=7)
        inset.xaxis.set_major_locator(MaxNLocator(3))
        inset.set_title("in contact", fontsize=8)
        ax.indicate_inset_zoom(inset, edgecolor="0.4")
    return figure


def _wall_points(wall: ContourGeometry | WallLine, x: np.ndarray, y: np.ndarray):
    """(xs, ys) of the contour over the arc length the path (x, y) covers, plus 10%."""
    surface = as_surface(wall)
    along = surface.frame(x, y).s  # m, the path's closest points on the wall
    if math.isfinite(surface.length):  # a closed contour: s wraps at its length
        along = np.unwrap(along, period=surface.length)
    margin = 0.1 * max(np.ptp(along), 1e-3)
    points = np.array(
        [surface.point_at(s) for s in np.linspace(along.min() - margin, along.max() + margin, 200)]
    )
    return points[:, 0], points[:, 1]


def _draw_path(ax, wall, x: np.ndarray, y: np.ndarray) -> None:
    """The wall segment (wall = (xs, ys)) and the tool-tip path with its start."""
    ax.plot(*wall, "k-", linewidth=3, alpha=0.6, label="wall")
    ax.plot(x, y, "-", color="C0", linewidth=1.2, label="tool tip")
    ax.plot(x[0], y[0], "o", color="C0", markersize=4, label="start")
    ax.grid(True, alpha=0.3)


def _padded(values: np.ndarray, fraction: float = 0.1) -> tuple[float, float]:
    """Limits around values with a margin (at least 0.1 mm) on each side."""
    pad = max(fraction * np.ptp(values), 1e-4)
    return float(values.min() - pad), float(values.max() + pad)


def _focus_after_transient(ax, *runs: tuple[dict, np.ndarray], include=None) -> None:
    """Y limits fitted to each run's (logs, values) after its first contact + TRANSIENT,
    so the impact spike does not flatten what the thesis's figures discuss; a note on
    the axes says what is clipped. `include` (low, high), e.g. a thesis band, is kept
    inside the limits too."""
    kept, whole = [], []
    for logs, values in runs:
        contact = first_contact_time(logs)
        if contact is not None:
            kept.append(values[logs["t"] >= contact + TRANSIENT])
            whole.append(values)
    _fit_ylim(ax, kept, whole, include)


def _fit_ylim(ax, kept: list[np.ndarray], whole: list[np.ndarray], include=None) -> None:
    """Y limits around the `kept` values (and `include`), noting what of `whole` they
    clip; nothing if no values are kept."""
    kept = [k for k in kept if k.size]
    if not kept:
        return
    low, high = _padded(np.concatenate(kept), fraction=0.5)
    if include is not None:
        margin = 0.05 * (include[1] - include[0])
        low, high = min(low, include[0] - margin), max(high, include[1] + margin)
    ax.set_ylim(low, high)
    whole = np.concatenate(whole)
    if whole.min() < low or whole.max() > high:
        ax.text(
            0.99,
            0.02,
            f"clipped: the first-contact transient spans [{whole.min():.3g}, {whole.max():.3g}]",
            transform=ax.transAxes,
            ha="right",
            va="bottom",
            fontsize=7,
        )


def _force_panel(ax, logs: dict, thesis: bool) -> None:
    """F_N vs F_ref over time on ax, over the thesis's force band if `thesis`, fitted
    after the first-contact transient."""
    lines = _with_reference(logs["F_N"], logs["F_ref"])
    _plot_time_series(ax, logs["t"], lines, f"normal force {log_schema.label('F_N')}")
    band = _force_band(ax) if thesis else None
    _focus_after_transient(ax, (logs, logs["F_N"]), (logs, logs["F_ref"]), include=band)


def _position_panel(ax, logs: dict, thesis: bool) -> None:
    """s vs s_ref over time on ax, the thesis's ±ERROR_BAND around s_ref if `thesis`."""
    t = logs["t"]
    _plot_time_series(ax, t, _with_reference(logs["s"], logs["s_ref"]), S_LABEL)
    if thesis:
        _tangential_band(ax, t, logs["s_ref"])


def normal_force_figure(logs: dict, number=None) -> Figure:
    """F_N vs F_ref over time (thesis 3.2.2), over the thesis's force band when it is
    the thesis's figure (a number)."""
    figure, (ax,) = _new_figure(_thesis_title(number, "Actual and reference normal force"))
    _force_panel(ax, logs, number is not None)
    return figure


def y_position_figure(logs: dict, number=None) -> Figure:
    """Tool-tip position along the wall vs its reference over time (thesis 3.2.3), the
    thesis's ±ERROR_BAND around the reference shaded when it is the thesis's figure."""
    plain = "Actual and reference position along the wall"
    figure, (ax,) = _new_figure(_thesis_title(number, plain))
    _position_panel(ax, logs, number is not None)
    return figure


def joint_angles_figure(logs: dict, number=None) -> Figure:
    """q1, q2 over time (thesis 3.2.4, 4.5)."""
    figure, (ax,) = _new_figure(_thesis_title(number, "Shoulder and elbow positions"))
    _plot_time_series(
        ax, logs["t"], _joint_lines(logs["q"], "q"), f"joint angle [{log_schema.unit('q')}]"
    )
    return figure


def joint_torques_figure(logs: dict, number=None) -> Figure:
    """τ1 (top) and τ2 (bottom) over time (thesis 3.2.5), each on its own axis fitted to
    its torque after the first-contact transient (the impact's spike of one joint would
    flatten the other's torque on a shared axis)."""
    title = _thesis_title(number, "Shoulder (top) and elbow (bottom) torques")
    figure, axes = _new_figure(title, rows=2, size=DOUBLE)
    unit = log_schema.unit("tau")
    for joint, (ax, name) in enumerate(zip(axes, JOINTS, strict=True)):
        i, tau = joint + 1, logs["tau"][:, joint]
        _plot_time_series(ax, logs["t"], [(tau, f"τ{i} ({name})", "-")], f"{name} τ{i} [{unit}]")
        _focus_after_transient(ax, (logs, tau))
    axes[0].set_xlabel("")
    return figure


def y_and_force_figure(logs: dict, number="4.4") -> Figure:
    """Thesis 4.4: position along the wall vs reference (top), F_N vs reference
    (bottom), each over the thesis's band when it is the thesis's figure (a number)."""
    plain = "Actual and reference position along the wall (top) and normal force (bottom)"
    figure, (top, bottom) = _new_figure(_thesis_title(number, plain), rows=2, size=DOUBLE)
    _position_panel(top, logs, number is not None)
    _force_panel(bottom, logs, number is not None)
    top.set_xlabel("")
    return figure


def torque_and_chattering_figure(logs: dict, joint: int, number=None) -> Figure:
    """Thesis 4.6 (joint 0, shoulder) and 4.7 (joint 1, elbow): τ (top), its Γ (bottom).

    Γ is eq. 4.1 applied to the torque itself (`gamma_tau`), as in the thesis. The
    torque is not clipped: these figures are about the first contact's chattering.
    """
    name = JOINTS[joint]
    caption = f"{name.capitalize()} torque (top) and chattering (bottom)"
    figure, (top, bottom) = _new_figure(_thesis_title(number, caption), 2, DOUBLE)
    t, i = logs["t"], joint + 1
    _plot_time_series(
        top, t, [(logs["tau"][:, joint], f"τ{i}", "-")], f"{name} τ{i} [{log_schema.unit('tau')}]"
    )
    lines = [(logs["gamma_tau"][:, joint], f"Γ of τ{i}", "-")]
    _plot_time_series(bottom, t, lines, f"chattering Γ of τ{i} [{log_schema.unit('gamma_tau')}]")
    top.set_xlabel("")
    return figure


def gains_figure(logs: dict, number="4.8") -> Figure:
    """Thesis 4.8: the feedforward gains k_V, k_F over time."""
    figure, (ax,) = _new_figure(_thesis_title(number, "Feedforward gains k_V and k_F"))
    lines = [(logs["k_V"], "k_V", "-"), (logs["k_F"], "k_F", "-")]
    _plot_time_series(ax, logs["t"], lines, "feedforward gain [–]")
    return figure


def tuner_chattering_figure(logs: dict, corners: MembershipCorners | None = None) -> Figure:
    """The fuzzy tuner's chattering inputs over time: Γ1 of U_PID_F (top), Γ2 of U_PID_V
    (bottom), eq. 4.1 (the logged `gamma`), with the Γ membership corners (figure 4.1)
    when given. Not a figure of the thesis."""
    figure, axes = _new_figure(
        "The fuzzy tuner's chattering Γ (eq. 4.1) of U_PID_F (top) and U_PID_V (bottom)",
        rows=2,
        size=DOUBLE,
    )
    unit = log_schema.unit("gamma")
    for i, (ax, of) in enumerate(zip(axes, ("U_PID_F", "U_PID_V"), strict=True)):
        name = f"Γ{i + 1}"
        _plot_time_series(ax, logs["t"], [(logs["gamma"][:, i], name, "-")], f"{name} [{unit}]")
        ax.set_ylabel(f"{name} of {of} [{unit}]")
        if corners is not None:
            for value, which, style in ((corners.small, "small", ":"), (corners.big, "big", "-.")):
                label = f"Γ {which} = {value:g}"
                ax.axhline(value, color="0.4", linestyle=style, linewidth=1, label=label)
            ax.legend(loc="best")
    axes[0].set_xlabel("")
    return figure


def _difference(constant_logs: dict, fuzzy_logs: dict, error) -> tuple[np.ndarray, ...]:
    """(t, fuzzy − constant, fuzzy's samples in t): the difference of the two runs'
    errors at fuzzy's samples within the constant run's time span (the constant error
    interpolated there: exact where both runs share their sample times)."""
    t_f, t_c = fuzzy_logs["t"], constant_logs["t"]
    if not (t_f.size and t_c.size):
        return np.empty(0), np.empty(0), np.zeros(t_f.shape, bool)
    common = (t_f >= t_c[0]) & (t_f <= t_c[-1])
    t = t_f[common]
    return t, error(fuzzy_logs)[common] - np.interp(t, t_c, error(constant_logs)), common


def error_comparison_figure(
    constant_logs: dict, fuzzy_logs: dict, quantity: str, thesis: bool = True
) -> Figure:
    """Thesis 4.9 (quantity "y": s_ref − s [m], y_ref − y on the thesis wall) and 4.10
    ("force": F_ref − F_N [N]).

    Top: constant gains (chapter 3) and fuzzy tuning (chapter 4), each against its own
    time samples, over the thesis's band of that error (4.9's ±ERROR_BAND). Bottom:
    fuzzy − constant, at the fuzzy run's samples within the constant run's span (the
    two curves lie within a fraction of a millimetre of each other on the top panel).
    Titled with the thesis's figure number, and banded, unless `thesis` is False.
    """
    if quantity not in ERRORS:
        raise ValueError(f"quantity must be one of {sorted(ERRORS)}, got {quantity!r}")
    number, error, ylabel, band, plain = ERRORS[quantity]
    band = band if thesis else None
    title = _thesis_title(number if thesis else None, plain)
    figure, (top, bottom) = _new_figure(title, rows=2, size=DOUBLE)
    for logs, label, style in (
        (constant_logs, "constant gains", "--"),
        (fuzzy_logs, "fuzzy tuning", "-"),
    ):
        _plot_time_series(top, logs["t"], [(error(logs), label, style)], ylabel)
    if band is not None:
        _tangential_band(top)
    _focus_after_transient(
        top, (constant_logs, error(constant_logs)), (fuzzy_logs, error(fuzzy_logs)), include=band
    )
    top.axhline(0.0, color="k", linewidth=0.6)
    top.legend(loc="best")
    top.set_xlabel("")

    t, difference, common = _difference(constant_logs, fuzzy_logs, error)
    unit = ylabel[ylabel.rindex("[") :]
    _plot_time_series(bottom, t, [(difference, DIFFERENCE_LABEL, "-")], f"fuzzy − constant {unit}")
    bottom.axhline(0.0, color="k", linewidth=0.6)
    bottom.legend(loc="best")
    contacts = [first_contact_time(constant_logs), first_contact_time(fuzzy_logs)]
    if t.size and None not in contacts:  # fitted after both runs' transients
        _fit_ylim(bottom, [difference[t >= max(contacts) + TRANSIENT]], [difference])
    return figure


# --- chapter 4 fuzzy logic ---


def membership_figure(
    corners: MembershipCorners,
    number,
    xlabel: str,
    caption: str = "Trapezoid membership functions",
) -> Figure:
    """Thesis 4.1 (Γ) and 4.2 (E): μ_Small and μ_Big over the input, corners marked;
    `caption` the title for number None."""
    figure, (ax,) = _new_figure(_thesis_title(number, caption))
    grid = np.linspace(0.0, 1.25 * corners.big, 501)
    x = np.unique(np.concatenate([grid, [corners.small, corners.big]]))
    ax.plot(x, [mu_small(v, corners) for v in x], "-", label="μ_Small")
    ax.plot(x, [mu_big(v, corners) for v in x], "--", label="μ_Big")
    for value, name in ((corners.small, "small"), (corners.big, "big")):
        ax.axvline(value, color="0.5", linestyle=":", linewidth=1)
        ax.annotate(f"{name} = {value:g}", (value, 0.5), rotation=90, ha="right", va="center")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("membership μ [–]")
    ax.set_ylim(-0.05, 1.1)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="center right")
    return figure


def rule_surface_figure(params: FuzzyTunerParameters) -> Figure:
    """ΔK of eq. 4.3 over |e_F| and Γ1, for the force-error corners and the rules."""
    e_corners, g_corners = params.force_error_corners, params.gamma_corners
    figure, (ax,) = _new_figure("Fuzzy rule surface: ΔK of eq. 4.3 (Tables 4.1-4.3)")
    errors = np.linspace(0.0, 1.25 * e_corners.big, 81)
    gammas = np.linspace(0.0, 1.25 * g_corners.big, 81)
    dK = np.array(
        [
            [fuzzy_gain_change(e, g, e_corners, g_corners, params.rules) for e in errors]
            for g in gammas
        ]
    )
    filled = ax.contourf(errors, gammas, dK, levels=20, cmap="viridis")
    figure.colorbar(filled, ax=ax, label="ΔK [–] (gain change per sample = λ·ΔK)")
    for value in (e_corners.small, e_corners.big):
        ax.axvline(value, color="w", linestyle=":", linewidth=1)
    for value in (g_corners.small, g_corners.big):
        ax.axhline(value, color="w", linestyle=":", linewidth=1)
    ax.set_xlabel("force error |e_F| [N]")
    ax.set_ylabel("chattering Γ1 [N]")
    return figure


def frame_error_figure(logs: dict) -> Figure:
    """The estimated normal's angle from the contour's at the tip, over time (not in the
    thesis: a run with controller.frame = !EstimatedFrame)."""
    figure, (ax,) = _new_figure("The estimated task frame: normal angle error")
    lines = [(logs["normal_angle_error"], "n̂ against the contour's n", "-")]
    _plot_time_series(ax, logs["t"], lines, log_schema.label("normal_angle_error"))
    _focus_after_transient(ax, (logs, logs["normal_angle_error"]))
    return figure


# --- contours other than the thesis wall ---

THESIS_WALL = WallLine()  # x = 0.5 m, solid at x > 0.5 (Table 3.2.3)
ARROWS = 25  # force arrows along the path


def is_thesis_wall(wall: ContourGeometry | WallLine) -> bool:
    """Whether wall is the thesis's line x = 0.5 m with outward normal (−1, 0), in
    either form (WallLine, LineGeometry) and through any of its points."""
    surface = as_surface(wall)
    if not isinstance(surface, LineGeometry):
        return False
    line = surface.line
    same_normal = np.allclose(line.outward_normal, THESIS_WALL.outward_normal, rtol=0, atol=1e-9)
    return same_normal and abs(THESIS_WALL.penetration(*line.point)) <= 1e-9


def is_thesis_scenario(scenario: Scenario) -> bool:
    """Whether a run's figures are the thesis's (titled with its figure numbers): the
    thesis wall (is_thesis_wall) and the thesis's references (section 3.2, the
    defaults of ReferenceParameters). Other fields (friction, gains, controller) may
    differ: the figures still show the thesis's experiment."""
    return is_thesis_wall(scenario.wall.geometry()) and (
        scenario.references == ReferenceParameters()
    )


def _after_contact(logs: dict) -> np.ndarray:
    """Mask of the samples from the first contact on (none if it never touched)."""
    contact = first_contact_time(logs)
    if contact is None:
        return np.zeros(logs["t"].shape, dtype=bool)
    return logs["t"] >= contact


def _key_force(logs: dict, contact: np.ndarray, forces: np.ndarray) -> float:
    """The force arrows' key [N]: the reference force in contact to 2 significant digits
    (the largest arrow if there is no positive reference)."""
    reference = float(np.median(logs["F_ref"][contact]))
    if reference <= 0.0:
        reference = float(np.max(np.hypot(forces[:, 0], forces[:, 1]), initial=0.0))
    return float(f"{reference:.2g}") if reference > 0.0 else 1.0


def _arrow_samples(logs: dict) -> np.ndarray:
    """Indices of the samples in contact after the bouncing ends (else all in contact)."""
    touching = logs["F_N"] > 0.0
    start = statistics_start(contact_events(logs))
    settled = touching & (logs["t"] >= start) if start is not None else touching
    return np.flatnonzero(settled if settled.any() else touching)


def _spread_in_s(logs: dict, samples: np.ndarray) -> np.ndarray:
    """Up to ARROWS of `samples`, the nearest to evenly spaced s (once each): the tool
    rests at the end of its move, and arrows evenly spaced in time would pile up there."""
    s = logs["s"][samples]
    order = np.argsort(s, kind="stable")
    targets = np.linspace(s.min(), s.max(), ARROWS)
    nearest = np.clip(np.searchsorted(s[order], targets), 0, s.size - 1)
    return np.unique(samples[order][nearest])


def contour_forces_figure(logs: dict, wall: ContourGeometry | WallLine) -> Figure:
    """The path figure's contour and tool-tip path with the measured contact force
    F_measured as arrows at the tip: up to ARROWS of them, evenly spaced in s over the
    samples in contact (F_N > 0) after the first-contact bouncing (all samples in
    contact if it never ends), on one scale, the key's force (the reference) as long as
    1/5 of the path's extent."""
    figure, (ax,) = _new_figure("Tool-tip path and contact force on the contour")
    x, y = logs["x"], logs["y"]
    _draw_path(ax, _wall_points(wall, x, y), x, y)
    contact = _arrow_samples(logs)
    if contact.size:
        at = _spread_in_s(logs, contact)
        forces = logs["F_measured"][at]
        key = _key_force(logs, contact, forces)
        scale = key / (max(np.ptp(x), np.ptp(y), 1e-3) / 5)  # N per m of arrow
        arrows = ax.quiver(
            x[at],
            y[at],
            forces[:, 0],
            forces[:, 1],
            angles="xy",
            scale_units="xy",
            scale=scale,
            color="C3",
            width=0.004,
            label="contact force F_measured",
        )
        ax.quiverkey(arrows, 0.75, 0.06, key, f"{key:g} N", labelpos="E", coordinates="axes")
        # The arrows' heads inside the axes too.
        ax.update_datalim(np.column_stack([x[at], y[at]]) + forces / scale)
        ax.autoscale_view()
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(log_schema.label("x"))
    ax.set_ylabel(log_schema.label("y"))
    ax.legend(loc="best")
    return figure


def force_along_contour_figure(logs: dict) -> Figure:
    """F_N and F_ref against s from the first contact on (top) and over time (bottom):
    a contour other than the thesis's, so no thesis band."""
    figure, (top, bottom) = _new_figure(
        "Normal force along the contour (top) and over time (bottom)",
        rows=2,
        size=DOUBLE,
        sharex=False,
    )
    ylabel = f"normal force {log_schema.label('F_N')}"
    after = _after_contact(logs)
    lines = _with_reference(logs["F_N"][after], logs["F_ref"][after])
    _plot_time_series(top, logs["s"][after], lines, ylabel)
    top.set_xlabel(S_LABEL)
    _focus_after_transient(top, (logs, logs["F_N"]), (logs, logs["F_ref"]))
    _force_panel(bottom, logs, thesis=False)
    return figure


def tangential_error_figure(logs: dict) -> Figure:
    """e_s = s_ref − s against s from the first contact on (a contour other than the
    thesis's: no thesis band)."""
    figure, (ax,) = _new_figure("Tangential error along the contour")
    after = _after_contact(logs)
    lines = [(logs["e_s"][after], "s_ref − s", "-")]
    _plot_time_series(ax, logs["s"][after], lines, log_schema.label("e_s"))
    ax.set_xlabel(S_LABEL)
    ax.axhline(0.0, color="k", linewidth=0.6)
    return figure


# --- writers ---

# What a writer writes: (file name without extension, a function making the figure).
FigureList = list[tuple[str, Callable[[], Figure]]]


def _write(out_dir, figures: FigureList, fmt: str = "png") -> list[Path]:
    """Makes, saves and drops each figure in turn (one in memory at a time), as
    `<name>.<fmt>` files in out_dir (fmt one of FORMATS).

    Each file appears whole (written under a temporary name, then renamed), like the
    other files of a run folder.
    """
    if fmt not in FORMATS:
        raise ValueError(f"figure format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, make in figures:
        path = out_dir / f"{name}.{fmt}"
        paths.append(atomic_write(path, lambda tmp, make=make: make().savefig(tmp, format=fmt)))
    return paths


def _contour_figures(logs: dict, wall: ContourGeometry | WallLine) -> FigureList:
    return [
        ("fig_contour_forces", lambda: contour_forces_figure(logs, wall)),
        ("fig_contour_force_vs_s", lambda: force_along_contour_figure(logs)),
        ("fig_contour_tangential_error", lambda: tangential_error_figure(logs)),
    ]


def _run_extras(logs: dict, wall: ContourGeometry | WallLine) -> FigureList:
    """The frame's angle error when the controller estimated its frame, and the contour
    figures unless the wall is the thesis's (a tilted or shifted line gets them, as any
    other contour does)."""
    extras = []
    if "normal_angle_error" in logs:
        extras.append(("fig_frame_angle_error", lambda: frame_error_figure(logs)))
    if not is_thesis_wall(wall):
        extras += _contour_figures(logs, wall)
    return extras


def _numbered(thesis: bool):
    """number → itself for the thesis's scenario, None (a plain title) otherwise."""
    return (lambda number: number) if thesis else (lambda number: None)


def _constant_run_figures(logs: dict, wall, thesis: bool) -> FigureList:
    """Thesis figures 3.2.1-3.2.5 (a run with constant or no feedforward gains)."""
    n = _numbered(thesis)
    return [
        ("fig_3.2.1_path", lambda: path_figure(logs, wall, n("3.2.1"))),
        ("fig_3.2.2_normal_force", lambda: normal_force_figure(logs, n("3.2.2"))),
        ("fig_3.2.3_y_position", lambda: y_position_figure(logs, n("3.2.3"))),
        ("fig_3.2.4_joint_angles", lambda: joint_angles_figure(logs, n("3.2.4"))),
        ("fig_3.2.5_joint_torques", lambda: joint_torques_figure(logs, n("3.2.5"))),
    ]


def _fuzzy_run_figures(
    logs: dict,
    wall,
    tuner: FuzzyTunerParameters | None,
    thesis: bool,
    comparisons: FigureList = (),
) -> FigureList:
    """Thesis figures 4.1-4.8 of a fuzzy-tuned run (4.1, 4.2 and the rule surface only
    with the tuner's parameters), the tuner's Γ, and `comparisons` (4.9-4.10) after 4.8."""
    n = _numbered(thesis)
    figures = []
    if tuner is not None:
        error_label = "force error E = |e_F| [N]"
        if tuner.force_error_corners == tuner.position_error_corners:
            error_label += " (same corners for |e_s| [m])"
        figures += [
            (
                "fig_4.1_membership_gamma",
                lambda: membership_figure(
                    tuner.gamma_corners,
                    n("4.1"),
                    "chattering Γ [N]",
                    "Trapezoid membership functions for the chattering Γ",
                ),
            ),
            (
                "fig_4.2_membership_error",
                lambda: membership_figure(
                    tuner.force_error_corners,
                    n("4.2"),
                    error_label,
                    "Trapezoid membership functions for the error E",
                ),
            ),
        ]
    figures += [
        ("fig_4.3_path", lambda: path_figure(logs, wall, n("4.3"))),
        ("fig_4.4_y_and_force", lambda: y_and_force_figure(logs, n("4.4"))),
        ("fig_4.5_joint_angles", lambda: joint_angles_figure(logs, n("4.5"))),
        (
            "fig_4.6_shoulder_torque_chattering",
            lambda: torque_and_chattering_figure(logs, 0, n("4.6")),
        ),
        (
            "fig_4.7_elbow_torque_chattering",
            lambda: torque_and_chattering_figure(logs, 1, n("4.7")),
        ),
        ("fig_4.8_gains", lambda: gains_figure(logs, n("4.8"))),
        *comparisons,
        (
            "fig_tuner_chattering",
            lambda: tuner_chattering_figure(logs, tuner.gamma_corners if tuner else None),
        ),
    ]
    if tuner is not None:
        figures.append(("fig_rule_surface", lambda: rule_surface_figure(tuner)))
    return figures


def write_contour_figures(
    logs: dict, wall: ContourGeometry | WallLine, out_dir, fmt: str = "png"
) -> list[Path]:
    """The contact force along the path, F_N against s, e_s against s, in out_dir."""
    return _write(out_dir, _contour_figures(logs, wall), fmt)


def run_figures(logs: dict, scenario: Scenario) -> FigureList:
    """The figures that fit one run of `scenario`, as (file name, make) pairs.

    A run with the fuzzy tuner (its logs hold the tuner's `gamma`; k_V and k_F alone do
    not tell, a constant-gain run logs them too) gets chapter 4's figures of one run:
    4.1-4.8 (membership functions, path, position and force, joint angles, each joint's
    torque and chattering, the gains), the tuner's Γ and the rule surface; any other run
    (constant gains, none) chapter 3's 3.2.1-3.2.5. Either also gets the frame's angle
    error when the controller estimated its frame, and the contour figures off the
    thesis wall. Titles carry the thesis's figure numbers only for the thesis's scenario
    (is_thesis_scenario); file names always do.
    """
    wall = scenario.wall.geometry()
    thesis = is_thesis_scenario(scenario)
    if "gamma" in logs:
        tuner = scenario.feedforward
        tuner = tuner if isinstance(tuner, FuzzyTunerParameters) else None
        figures = _fuzzy_run_figures(logs, wall, tuner, thesis)
    else:
        figures = _constant_run_figures(logs, wall, thesis)
    return figures + _run_extras(logs, wall)


def write_run_figures(logs: dict, scenario: Scenario, out_dir, fmt: str = "png") -> list[Path]:
    """run_figures(logs, scenario) as `fmt` files (FORMATS) in out_dir; returns their
    paths. What `contour run` and `contour figures` write."""
    return _write(out_dir, run_figures(logs, scenario), fmt)


def write_chapter3_figures(
    logs: dict,
    wall_line: ContourGeometry | WallLine,
    out_dir,
    fmt: str = "png",
    thesis: bool | None = None,
) -> list[Path]:
    """Thesis figures 3.2.1-3.2.5 from the constant-gain run, as `fmt` files in out_dir,
    the frame's angle error when the controller estimated its frame, and the contour
    figures unless the wall is the thesis's. Titled with thesis numbers if `thesis`,
    which defaults to is_thesis_wall(wall_line) (the references are not known here).

    For one run, write_run_figures is the entry point: it picks this set or the fuzzy
    run's by the logs, and numbers titles by the whole scenario.
    """
    if thesis is None:
        thesis = is_thesis_wall(wall_line)
    figures = _constant_run_figures(logs, wall_line, thesis)
    return _write(out_dir, figures + _run_extras(logs, wall_line), fmt)


def write_chapter4_figures(
    ch4_logs: dict,
    ch3_logs: dict,
    wall_line: WallLine,
    tuner_params: FuzzyTunerParameters,
    out_dir,
    fmt: str = "png",
) -> list[Path]:
    """Thesis figures 4.1-4.10, the tuner's Γ and the rule surface, as `fmt` files in
    out_dir, titled with thesis numbers (`contour reproduce`).

    ch4_logs is the fuzzy-tuned run, ch3_logs the constant-gain run it is compared with
    (figures 4.9-4.10).
    """
    comparisons = [
        ("fig_4.9_y_error", lambda: error_comparison_figure(ch3_logs, ch4_logs, "y")),
        ("fig_4.10_force_error", lambda: error_comparison_figure(ch3_logs, ch4_logs, "force")),
    ]
    figures = _fuzzy_run_figures(ch4_logs, wall_line, tuner_params, True, comparisons)
    return _write(out_dir, figures, fmt)


def _read_run(folder: Path) -> tuple[dict, Scenario]:
    logs = log_schema.read_log(folder / "log.npz")
    scenario = scenario_from_yaml((folder / "scenario.yaml").read_text(), str(folder))
    return logs, scenario


def regenerate(folder, fmt: str = "png", into=None) -> list[Path]:
    """Every figure of a run folder (write_run_figures) or of a `contour reproduce`
    folder, which holds thesis_ch3/ and thesis_ch4/ (chapters 3 and 4 in figures/, or
    in `into`), from its files alone: log.npz and scenario.yaml; as `fmt` files
    (FORMATS)."""
    folder = Path(folder)
    if (folder / "thesis_ch3").is_dir() and (folder / "thesis_ch4").is_dir():
        logs3, s3 = _read_run(folder / "thesis_ch3")
        logs4, s4 = _read_run(folder / "thesis_ch4")
        wall = s3.wall.geometry()
        out = Path(into) if into is not None else folder / "figures"
        return write_chapter3_figures(logs3, wall, out, fmt) + write_chapter4_figures(
            logs4, logs3, wall, s4.feedforward, out, fmt
        )
    logs, scenario = _read_run(folder)
    return write_run_figures(logs, scenario, folder, fmt)
