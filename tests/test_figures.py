"""Figures of the thesis from small synthetic logs; the contour figures also from one
short simulated run on a disc."""

import math
import re

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.contour import ContourSet
from matplotlib.patches import Rectangle
from matplotlib.quiver import Quiver, QuiverKey

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.log_schema import write_log
from contour_tracking.diagrams.metrics import (
    TRANSIENT,
    contact_events,
    first_contact_time,
    statistics_start,
)
from contour_tracking.diagrams.outputs import diagram_dot, write_diagram_picture
from contour_tracking.diagrams.scenario import load_scenario, scenario_to_yaml
from contour_tracking.diagrams.studies import claims, figures
from contour_tracking.systems.contour import Circle, as_surface
from contour_tracking.systems.fuzzy_tuner import FuzzyTunerParameters, MembershipCorners
from contour_tracking.systems.wall_line import WallLine

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
WALL = WallLine()  # the thesis wall x = 0.5 m, solid at x > 0.5

CHAPTER3_FILES = {
    "fig_3.2.1_path.png",
    "fig_3.2.2_normal_force.png",
    "fig_3.2.3_y_position.png",
    "fig_3.2.4_joint_angles.png",
    "fig_3.2.5_joint_torques.png",
}
CHAPTER4_FILES = {
    "fig_4.1_membership_gamma.png",
    "fig_4.2_membership_error.png",
    "fig_4.3_path.png",
    "fig_4.4_y_and_force.png",
    "fig_4.5_joint_angles.png",
    "fig_4.6_shoulder_torque_chattering.png",
    "fig_4.7_elbow_torque_chattering.png",
    "fig_4.8_gains.png",
    "fig_4.9_y_error.png",
    "fig_4.10_force_error.png",
    "fig_tuner_chattering.png",
    "fig_rule_surface.png",
}
# A fuzzy run alone: chapter 4's figures but the comparisons with a constant-gain run.
FUZZY_RUN_FILES = CHAPTER4_FILES - {"fig_4.9_y_error.png", "fig_4.10_force_error.png"}
CONTOUR_FILES = {
    "fig_contour_forces.png",
    "fig_contour_force_vs_s.png",
    "fig_contour_tangential_error.png",
}


def _synthetic_logs(n: int = 300, seed: int = 0, fuzzy: bool = False) -> dict:
    """Plausible logs: 3 cm approach to the wall, then 10 N ± ripple while sliding in +y."""
    rng = np.random.default_rng(seed)
    t = 0.002 * np.arange(n)  # s
    approach = np.minimum(t / 0.1, 1.0)
    x = 0.47 + 0.0301 * approach  # m, ends 0.1 mm into the wall
    s_ref = 0.2 + 0.01 * t  # m
    y = s_ref + 0.002 * np.sin(20 * t)  # m, on the thesis wall s = y
    F_N = np.where(x > 0.5, 10.0 + 2.0 * np.sin(30 * t) + rng.normal(0, 0.1, n), 0.0)  # N
    q = np.column_stack([-0.17 + 0.05 * t, 1.47 - 0.1 * approach])  # rad
    tau = np.column_stack([5 * np.sin(7 * t), 3 * np.cos(5 * t)]) + rng.normal(0, 0.2, (n, 2))
    gamma_tau = np.vstack([np.abs(tau[0]), np.abs(np.diff(tau, axis=0))]).cumsum(axis=0)
    logs = {
        "t": t,
        "q": q,
        "x": x,
        "y": y,
        "s": y,
        "s_ref": s_ref,
        "F_N": F_N,
        "F_ref": np.full(n, 10.0),
        "tau": tau,  # N·m
        "tau_cmd": tau,
        "F_measured": np.column_stack([-F_N, np.zeros(n)]),  # N, into the wall's normal
        "u_pid": rng.normal(0, 1, (n, 2)),  # N
        "e_s": s_ref - y,
        "k_V": np.full(n, 1.5),
        "k_F": np.full(n, 1.5),
        "gamma_tau": gamma_tau,
    }
    if fuzzy:  # tracks y a little better: the two runs' errors differ
        logs["y"] = logs["s"] = s_ref + 0.0015 * np.sin(20 * t)
        logs["e_s"] = s_ref - logs["y"]
        logs["k_V"] = 1.0 + 1e-4 * np.arange(n)
        logs["k_F"] = 1.0 - 5e-5 * np.arange(n)
        logs["gamma"] = np.abs(rng.normal(0, 1, (n, 2))).cumsum(axis=0)
    return logs


@pytest.fixture(scope="module")
def ch3_logs():
    return _synthetic_logs(300, seed=1)


@pytest.fixture(scope="module")
def ch4_logs():
    return _synthetic_logs(250, seed=2, fuzzy=True)  # another length: own time axis


@pytest.fixture(scope="module")
def disc_run():
    """(logs, wall) of 3 s of chapter 3's experiment on the disc of radius 0.1 m."""
    scenario = load_scenario("circle_convex", ["duration=3"])
    return simulate(scenario).logs, scenario.wall.geometry()


def _line(ax, label):
    (line,) = [line for line in ax.get_lines() if line.get_label() == label]
    return line


# --- writers ---


def _assert_pngs(paths, out_dir, expected_names):
    assert plt.get_fignums() == []  # no figure left open in pyplot
    assert {path.name for path in paths} == expected_names
    assert len(paths) == len(expected_names)
    assert {path.name for path in out_dir.iterdir()} == expected_names  # nothing else
    for path in paths:
        content = path.read_bytes()
        assert content.startswith(PNG_SIGNATURE), path.name
        assert len(content) > 1000, path.name  # more than an empty canvas header


def test_chapter3_writer_makes_exactly_its_pngs(ch3_logs, tmp_path):
    plt.close("all")
    out_dir = tmp_path / "new" / "ch3"  # created on demand
    paths = figures.write_chapter3_figures(ch3_logs, WALL, out_dir)
    _assert_pngs(paths, out_dir, CHAPTER3_FILES)


def test_chapter4_writer_makes_exactly_its_pngs(ch4_logs, ch3_logs, tmp_path):
    plt.close("all")
    paths = figures.write_chapter4_figures(
        ch4_logs, ch3_logs, WALL, FuzzyTunerParameters(), tmp_path
    )
    _assert_pngs(paths, tmp_path, CHAPTER4_FILES)


# --- labels, units, titles ---


@pytest.mark.parametrize(
    "make, title_start, ylabel_units",
    [
        (lambda logs: figures.normal_force_figure(logs, "3.2.2"), "Figure 3.2.2:", ["[N]"]),
        (lambda logs: figures.y_position_figure(logs, "3.2.3"), "Figure 3.2.3:", ["[m]"]),
        (lambda logs: figures.joint_angles_figure(logs, "4.5"), "Figure 4.5:", ["[rad]"]),
        (
            lambda logs: figures.joint_torques_figure(logs, "3.2.5"),
            "Figure 3.2.5:",
            ["[N·m]", "[N·m]"],  # one axis per joint
        ),
        (figures.y_and_force_figure, "Figure 4.4:", ["[m]", "[N]"]),
        (
            lambda logs: figures.torque_and_chattering_figure(logs, 0, "4.6"),
            "Figure 4.6: Shoulder",
            ["[N·m]", "[N·m]"],
        ),
        (figures.gains_figure, "Figure 4.8:", ["[–]"]),
    ],
)
def test_time_series_are_titled_and_labelled_with_units(ch4_logs, make, title_start, ylabel_units):
    figure = make(ch4_logs)
    assert figure.get_suptitle().startswith(title_start)
    axes = figure.axes
    assert len(axes) == len(ylabel_units)
    for ax, unit in zip(axes, ylabel_units, strict=True):
        assert unit in ax.get_ylabel()
    assert "[s]" in axes[-1].get_xlabel()  # time on the bottom axis


def test_normal_force_actual_solid_reference_dashed(ch3_logs):
    (ax,) = figures.normal_force_figure(ch3_logs, "3.2.2").axes
    actual, reference = _line(ax, "actual"), _line(ax, "reference")
    assert actual.get_linestyle() == "-"
    assert reference.get_linestyle() == "--"
    np.testing.assert_array_equal(actual.get_ydata(), ch3_logs["F_N"])
    np.testing.assert_array_equal(reference.get_ydata(), ch3_logs["F_ref"])
    assert ax.get_legend() is not None


def test_chattering_figure_shows_the_chosen_joint(ch4_logs):
    top, bottom = figures.torque_and_chattering_figure(ch4_logs, 1, "4.7").axes
    assert "elbow" in top.get_ylabel()
    np.testing.assert_array_equal(top.get_lines()[0].get_ydata(), ch4_logs["tau"][:, 1])
    np.testing.assert_array_equal(bottom.get_lines()[0].get_ydata(), ch4_logs["gamma_tau"][:, 1])


# --- path ---


def test_path_wall_is_x_half_over_the_y_range_of_the_path(ch3_logs):
    figure = figures.path_figure(ch3_logs, WALL, "3.2.1")
    ax = figure.axes[0]
    assert "[m]" in ax.get_xlabel() and "[m]" in ax.get_ylabel()
    wall = _line(ax, "wall")
    np.testing.assert_allclose(wall.get_xdata(), 0.5)
    y = ch3_logs["y"]
    assert min(wall.get_ydata()) <= y.min() and max(wall.get_ydata()) >= y.max()
    np.testing.assert_array_equal(_line(ax, "tool tip").get_xdata(), ch3_logs["x"])


def test_path_of_a_tilted_wall_lies_on_that_wall(ch3_logs):
    tilted = WallLine.from_point_normal((0.5, 0.2), (-1.0, 1.0))  # 45°, through (0.5, 0.2)
    wall = _line(figures.path_figure(ch3_logs, tilted, "3.2.1").axes[0], "wall")
    for x, y in zip(wall.get_xdata(), wall.get_ydata(), strict=True):
        assert tilted.penetration(x, y) == pytest.approx(0.0, abs=1e-12)
    # The segment spans the path's extent along the wall.
    tx, ty = tilted.tangent
    along_path = (ch3_logs["x"] - 0.5) * tx + (ch3_logs["y"] - 0.2) * ty
    along_wall = (np.asarray(wall.get_xdata()) - 0.5) * tx + (
        np.asarray(wall.get_ydata()) - 0.2
    ) * ty
    assert along_wall.min() <= along_path.min() and along_wall.max() >= along_path.max()


# --- error comparison ---


@pytest.mark.parametrize(
    "quantity, title_start, unit", [("force", "Figure 4.10:", "[N]"), ("y", "Figure 4.9:", "[m]")]
)
def test_error_comparison_plots_reference_minus_actual(
    ch3_logs, ch4_logs, quantity, title_start, unit
):
    figure = figures.error_comparison_figure(ch3_logs, ch4_logs, quantity)
    assert figure.get_suptitle().startswith(title_start)
    ax, _ = figure.axes  # the two runs' errors on top, their difference below
    assert unit in ax.get_ylabel()
    if quantity == "force":
        expected_fuzzy = ch4_logs["F_ref"] - ch4_logs["F_N"]
        expected_constant = ch3_logs["F_ref"] - ch3_logs["F_N"]
    else:
        expected_fuzzy = ch4_logs["s_ref"] - ch4_logs["s"]
        expected_constant = ch3_logs["s_ref"] - ch3_logs["s"]
    fuzzy, constant = _line(ax, "fuzzy tuning"), _line(ax, "constant gains")
    np.testing.assert_allclose(fuzzy.get_ydata(), expected_fuzzy)
    np.testing.assert_allclose(fuzzy.get_xdata(), ch4_logs["t"])
    np.testing.assert_allclose(constant.get_ydata(), expected_constant)
    np.testing.assert_allclose(constant.get_xdata(), ch3_logs["t"])
    assert ax.get_legend() is not None


def test_error_comparison_rejects_an_unknown_quantity(ch3_logs, ch4_logs):
    with pytest.raises(ValueError, match="quantity"):
        figures.error_comparison_figure(ch3_logs, ch4_logs, "velocity")


# --- fuzzy logic ---


@pytest.mark.parametrize("corners", [MembershipCorners(3.0, 200.0), MembershipCorners(0.1, 1.0)])
def test_membership_small_is_one_below_small_and_zero_beyond_big(corners):
    figure = figures.membership_figure(corners, "4.1", "chattering Γ [N]")
    (ax,) = figure.axes
    assert ax.get_xlabel() == "chattering Γ [N]"
    small = _line(ax, "μ_Small")
    x, mu = np.asarray(small.get_xdata()), np.asarray(small.get_ydata())
    assert corners.small in x and corners.big in x  # the corners themselves are drawn
    assert x.max() > corners.big
    np.testing.assert_array_equal(mu[x <= corners.small], 1.0)
    np.testing.assert_array_equal(mu[x >= corners.big], 0.0)
    between = (x > corners.small) & (x < corners.big)
    assert np.all(np.diff(mu[between]) < 0.0)  # strictly falling in between
    big = _line(ax, "μ_Big")
    np.testing.assert_allclose(np.asarray(big.get_ydata()), 1.0 - mu)


def test_rule_surface_spans_the_rule_strengths():
    params = FuzzyTunerParameters()  # rules A..D = 1, 0, 10, 3
    figure = figures.rule_surface_figure(params)
    ax = figure.axes[0]
    assert "[N]" in ax.get_xlabel() and "[N]" in ax.get_ylabel()
    (surface,) = [c for c in ax.collections if isinstance(c, ContourSet)]
    # The grid reaches the pure rule regions: big E & small Γ is rule C (10), small E &
    # big Γ is the dead zone B (0).
    assert surface.levels.min() <= params.rules.dK_SB
    assert surface.levels.max() >= params.rules.dK_BS


# --- contours other than the thesis wall ---


def test_chapter3_writer_adds_the_contour_figures_off_the_thesis_wall(disc_run, tmp_path):
    plt.close("all")
    logs, wall = disc_run
    paths = figures.write_chapter3_figures(logs, wall, tmp_path)
    _assert_pngs(paths, tmp_path, CHAPTER3_FILES | CONTOUR_FILES)


def test_chapter3_writer_on_the_thesis_scenarios_wall_writes_only_the_thesis_figures(
    ch3_logs, tmp_path
):
    wall = load_scenario("thesis_ch3").wall.geometry()  # a LineGeometry, as runs pass it
    paths = figures.write_chapter3_figures(ch3_logs, wall, tmp_path)
    _assert_pngs(paths, tmp_path, CHAPTER3_FILES)


@pytest.mark.parametrize(
    "wall, thesis",
    [
        (WallLine(), True),
        (as_surface(WallLine()), True),
        (WallLine((0.5, 0.2), (-1.0, 0.0)), True),  # the same line through another point
        (WallLine.from_point_normal((0.5, 0.35), (-math.sqrt(3) / 2, 0.5)), False),  # 30°
        (WallLine((0.55, 0.5), (-1.0, 0.0)), False),  # shifted
        (WallLine((0.5, 0.5), (1.0, 0.0)), False),  # solid on the other side
        (Circle().geometry(), False),
    ],
)
def test_only_the_line_x_half_solid_beyond_is_the_thesis_wall(wall, thesis):
    assert figures.is_thesis_wall(wall) is thesis


def _the_quiver(ax) -> Quiver:
    (quiver,) = [c for c in ax.collections if isinstance(c, Quiver)]
    return quiver


def test_force_arrows_are_the_measured_force_at_samples_in_contact(disc_run):
    logs, wall = disc_run
    figure = figures.contour_forces_figure(logs, wall)
    assert figure.get_suptitle() == "Tool-tip path and contact force on the contour"
    (ax,) = figure.axes
    quiver = _the_quiver(ax)
    assert quiver.angles == "xy" and quiver.scale_units == "xy"  # directions in x–y
    offsets = quiver.get_offsets()
    assert 20 <= len(offsets) <= figures.ARROWS
    samples = []
    for (ox, oy), u, v in zip(offsets, quiver.U, quiver.V, strict=True):
        (k,) = np.flatnonzero((logs["x"] == ox) & (logs["y"] == oy))
        assert logs["F_N"][k] > 0.0
        np.testing.assert_allclose([u, v], logs["F_measured"][k], rtol=1e-12)
        samples.append(k)
    # After the bouncing (not the impact's 70 N), evenly spread in s from end to end.
    start = statistics_start(contact_events(logs))
    assert all(logs["t"][k] >= start for k in samples)
    contact = np.flatnonzero((logs["F_N"] > 0.0) & (logs["t"] >= start))
    s_all = logs["s"][contact]
    s_arrows = np.sort(logs["s"][samples])
    spacing = np.ptp(s_all) / (figures.ARROWS - 1)
    assert s_arrows[0] - s_all.min() < spacing and s_all.max() - s_arrows[-1] < spacing
    assert np.max(np.diff(s_arrows)) < 2 * spacing
    # The key states its force and stands for 1/5 of the path's extent.
    (key,) = [a for a in ax.artists if isinstance(a, QuiverKey)]
    assert key.text.get_text() == f"{key.U:g} N"
    extent = max(np.ptp(logs["x"]), np.ptp(logs["y"]))
    assert key.U / quiver.scale == pytest.approx(extent / 5)
    assert key.U == pytest.approx(np.median(logs["F_ref"][contact]), rel=0.05)


def _after_first_contact(logs):
    return logs["t"] >= logs["t"][np.flatnonzero(logs["F_N"] > 0.0)[0]]


def test_force_along_a_straight_wall_is_against_s_from_first_contact(ch3_logs):
    figure = figures.force_along_contour_figure(ch3_logs)
    top, bottom = figure.axes
    after = _after_first_contact(ch3_logs)
    assert 0 < after.sum() < after.size  # the approach is left out
    actual = _line(top, "actual")
    np.testing.assert_array_equal(actual.get_xdata(), ch3_logs["s"][after])
    np.testing.assert_array_equal(actual.get_ydata(), ch3_logs["F_N"][after])
    np.testing.assert_array_equal(_line(top, "reference").get_ydata(), ch3_logs["F_ref"][after])
    assert top.get_xlabel() == figures.S_LABEL
    np.testing.assert_array_equal(_line(bottom, "actual").get_xdata(), ch3_logs["t"])
    assert "[s]" in bottom.get_xlabel()


def test_force_along_the_disc_is_against_a_continuous_s(disc_run):
    logs, _ = disc_run
    s = figures.force_along_contour_figure(logs).axes[0].get_lines()[0].get_xdata()
    np.testing.assert_array_equal(s, logs["s"][_after_first_contact(logs)])
    # The tip lands behind the disc's start, at s < 0 (a circle's s is in [−πR, πR)), and
    # s runs on without a jump of a turn there.
    assert s.min() < 0.0
    assert np.max(np.abs(np.diff(s))) < 1e-3  # m per 2 ms sample


def test_tangential_error_is_e_s_against_s_from_first_contact(ch3_logs, disc_run):
    (ax,) = figures.tangential_error_figure(ch3_logs).axes
    after = _after_first_contact(ch3_logs)
    (line,) = ax.get_lines()[:1]
    np.testing.assert_array_equal(line.get_ydata(), ch3_logs["e_s"][after])
    np.testing.assert_array_equal(line.get_xdata(), ch3_logs["s"][after])
    assert ax.get_ylabel() == "e_s [m]"
    # On the disc: e_s as logged, within centimetres (not a turn of 2πR = 0.63 m).
    logs, _ = disc_run
    (line,) = figures.tangential_error_figure(logs).axes[0].get_lines()[:1]
    np.testing.assert_array_equal(line.get_ydata(), logs["e_s"][_after_first_contact(logs)])
    assert np.max(np.abs(line.get_ydata())) < 0.05  # m


def test_contour_figures_of_a_run_that_never_touched(ch3_logs, tmp_path):
    plt.close("all")
    logs = dict(ch3_logs, F_N=np.zeros_like(ch3_logs["F_N"]))
    logs["F_measured"] = np.zeros((logs["t"].size, 2))
    paths = figures.write_contour_figures(logs, Circle().geometry(), tmp_path)
    _assert_pngs(paths, tmp_path, CONTOUR_FILES)
    assert not [c for c in figures.contour_forces_figure(logs, WALL).axes[0].collections]


# --- the thesis's bands ---


def _band(ax, label):
    """The artist labelled `label` on ax (a patch or a filled collection), and whether
    the legend names it."""
    (artist,) = [a for a in [*ax.patches, *ax.collections] if a.get_label() == label]
    legend = ax.get_legend()
    assert legend is not None and label in [t.get_text() for t in legend.get_texts()]
    return artist


def _assert_constant_band(ax, label, low, high):
    """ax shades [low, high] (across the whole axis) and keeps it inside its y-limits."""
    band = _band(ax, label)
    assert isinstance(band, Rectangle)
    assert band.get_y() == pytest.approx(low) and band.get_y() + band.get_height() == (
        pytest.approx(high)
    )
    bottom, top = ax.get_ylim()
    assert bottom <= low and top >= high


def _assert_band_around(ax, label, x, centre, half_width):
    """ax shades centre ± half_width over x (a polygon from fill_between)."""
    vertices = _band(ax, label).get_paths()[0].vertices
    offsets = vertices[:, 1] - np.interp(vertices[:, 0], x, centre)
    np.testing.assert_allclose(np.abs(offsets), half_width, rtol=1e-9)
    assert offsets.min() < 0 < offsets.max()  # both edges
    assert vertices[:, 0].min() == x.min() and vertices[:, 0].max() == x.max()


def test_the_bands_are_the_thesis_numbers_of_claims():
    assert figures.FORCE_BAND == (7.8, 12.9)
    assert figures.FORCE_BAND_LABEL == "thesis band 7.8–12.9 N"
    assert figures.ERROR_BAND == claims.ERROR_BAND == 0.01
    assert figures.ERROR_BAND_LABEL == "thesis band ±0.01 m"


@pytest.mark.parametrize(
    "make, panel",
    [
        (lambda logs: figures.normal_force_figure(logs, "3.2.2"), 0),
        (figures.y_and_force_figure, 1),
    ],
)
def test_force_figures_shade_the_thesis_force_band(impact_logs, make, panel):
    # F_N within 9.5-10.5 N after contact (and its transient, whose end the y-limits are
    # fitted to): the band is wider than the force's range, and still shown whole.
    logs = impact_logs
    F_N = np.where(logs["F_N"] > 0.0, 10.0 + 0.25 * (logs["F_N"] - 10.0), 0.0)
    ax = make(dict(logs, F_N=F_N)).axes[panel]
    _assert_constant_band(ax, figures.FORCE_BAND_LABEL, *figures.FORCE_BAND)


@pytest.mark.parametrize(
    "make, panel",
    [(lambda logs: figures.y_position_figure(logs, "3.2.3"), 0), (figures.y_and_force_figure, 0)],
)
def test_position_figures_shade_the_band_around_the_reference(ch3_logs, make, panel):
    ax = make(ch3_logs).axes[panel]
    band = figures.ERROR_BAND
    _assert_band_around(ax, figures.ERROR_BAND_LABEL, ch3_logs["t"], ch3_logs["s_ref"], band)


def test_the_thesis_comparison_shades_the_band_around_zero(ch3_logs, ch4_logs):
    band = figures.ERROR_BAND
    top = figures.error_comparison_figure(ch3_logs, ch4_logs, "y").axes[0]
    _assert_constant_band(top, figures.ERROR_BAND_LABEL, -band, band)


def _thesis_bands(figure) -> list[str]:
    """The labels of the thesis's bands on any axes of figure."""
    labels = (figures.FORCE_BAND_LABEL, figures.ERROR_BAND_LABEL)
    return [
        a.get_label()
        for ax in figure.axes
        for a in [*ax.patches, *ax.collections]
        if a.get_label() in labels
    ]


@pytest.mark.parametrize(
    "make",
    [
        figures.normal_force_figure,
        figures.y_position_figure,
        lambda logs: figures.y_and_force_figure(logs, None),
        lambda logs: figures.error_comparison_figure(logs, logs, "y", thesis=False),
        figures.force_along_contour_figure,
        figures.tangential_error_figure,
    ],
)
def test_a_figure_that_is_not_the_thesiss_draws_no_thesis_band(impact_logs, make):
    assert _thesis_bands(make(impact_logs)) == []


def _svg_texts(paths) -> str:
    """Every text of the SVG files (matplotlib writes each as a comment beside its glyphs)."""
    return "\n".join(t for p in paths for t in re.findall(r"<!-- (.*?) -->", p.read_text()))


def test_only_the_thesiss_scenarios_figure_files_carry_its_numbers(ch3_logs, disc_run, tmp_path):
    # The thesis's band values and figure numbers are in the thesis run's files, and in
    # no file of a run on another wall or with other references.
    thesis = figures.write_run_figures(ch3_logs, load_scenario("thesis_ch3"), tmp_path, "svg")
    text = _svg_texts(thesis)
    assert figures.FORCE_BAND_LABEL in text and figures.ERROR_BAND_LABEL in text
    assert "Figure 3.2.2" in text
    others = [
        (ch3_logs, load_scenario("thesis_ch3", ["references.normal_force=15"])),
        (disc_run[0], load_scenario("circle_convex")),
    ]
    for i, (logs, scenario) in enumerate(others):
        text = _svg_texts(figures.write_run_figures(logs, scenario, tmp_path / str(i), "svg"))
        for number in ("thesis band", "7.8–12.9", "±0.01", "Figure "):
            assert number not in text, (scenario.wall, number)


# --- one axis per joint's torque ---


@pytest.fixture(scope="module")
def impact_logs():
    """1.6 s of synthetic logs, a 160 N·m shoulder spike (and 40 N·m at the elbow) at
    first contact, a few N·m after it."""
    logs = _synthetic_logs(800, seed=3)
    t, contact = logs["t"], first_contact_time(logs)
    spike = (t >= contact) & (t < contact + 0.05)
    tau = logs["tau"].copy()
    tau[spike] += [160.0, -40.0]
    return dict(logs, tau=tau)


def test_each_joint_torque_has_its_own_axis_fitted_after_the_transient(impact_logs):
    logs = impact_logs
    figure = figures.joint_torques_figure(logs, "3.2.5")
    shoulder, elbow = figure.axes
    after = logs["t"] >= first_contact_time(logs) + TRANSIENT
    for joint, (ax, name) in enumerate(((shoulder, "shoulder"), (elbow, "elbow"))):
        assert name in ax.get_ylabel()
        (line,) = ax.get_lines()
        np.testing.assert_array_equal(line.get_ydata(), logs["tau"][:, joint])
        settled = logs["tau"][after, joint]
        low, high = ax.get_ylim()
        assert low <= settled.min() and high >= settled.max()  # all of it shown
        assert high - low <= 2.5 * np.ptp(settled)  # and not flattened by the spike
    assert shoulder.get_ylim()[1] < 100.0 and elbow.get_ylim()[0] > -20.0  # spikes clipped


# --- comparisons: the difference too ---


@pytest.mark.parametrize("quantity", ["y", "force"])
@pytest.mark.parametrize("fuzzy_is_longer", [False, True])
def test_comparison_shows_fuzzy_minus_constant(ch3_logs, ch4_logs, quantity, fuzzy_is_longer):
    constant, fuzzy = (ch4_logs, ch3_logs) if fuzzy_is_longer else (ch3_logs, ch4_logs)
    _, bottom = figures.error_comparison_figure(constant, fuzzy, quantity).axes
    error = figures.ERRORS[quantity][1]
    common = min(constant["t"].size, fuzzy["t"].size)  # both start at 0, 2 ms apart
    line = _line(bottom, figures.DIFFERENCE_LABEL)
    np.testing.assert_array_equal(line.get_xdata(), fuzzy["t"][:common])
    np.testing.assert_allclose(
        line.get_ydata(), error(fuzzy)[:common] - error(constant)[:common], rtol=0, atol=1e-12
    )
    assert "fuzzy − constant" in bottom.get_ylabel()


# --- a run's figures fit its scenario ---


def _titles(figure_list):
    return {name: make().get_suptitle() for name, make in figure_list}


def test_a_fuzzy_run_of_the_thesis_gets_chapter_4s_figures_with_thesis_numbers(ch4_logs):
    titles = _titles(figures.run_figures(ch4_logs, load_scenario("thesis_ch4")))
    assert {f"{name}.png" for name in titles} == FUZZY_RUN_FILES
    for name, title in titles.items():
        number = name.split("_")[1]
        if number[0].isdigit():
            assert title.startswith(f"Figure {number}: "), name
    assert titles["fig_4.8_gains"] == "Figure 4.8: Feedforward gain parameters"


def test_a_constant_run_gets_no_gains_or_chattering_figures(ch3_logs):
    names = {f"{n}.png" for n, _ in figures.run_figures(ch3_logs, load_scenario("thesis_ch3"))}
    assert names == CHAPTER3_FILES  # k_V, k_F logged, but no tuner's gamma


@pytest.mark.parametrize(
    "scenario, overrides",
    [
        ("thesis_ch4", ["references.normal_force=15"]),  # the thesis wall, other references
        ("circle_convex", ["feedforward=!FuzzyTunerParameters {}"]),
    ],
)
def test_a_fuzzy_run_of_another_scenario_gets_plain_titles(ch4_logs, scenario, overrides):
    chosen = load_scenario(scenario, overrides)
    assert not figures.is_thesis_scenario(chosen)
    titles = _titles(figures.run_figures(ch4_logs, chosen))
    assert "fig_4.8_gains" in titles and "fig_tuner_chattering" in titles
    assert not [t for t in titles.values() if t.startswith("Figure ")]
    assert titles["fig_4.8_gains"] == "Feedforward gains k_V and k_F"


def test_a_run_off_the_thesis_wall_gets_plain_titles_and_the_contour_figures(disc_run):
    logs, _ = disc_run
    titles = _titles(figures.run_figures(logs, load_scenario("circle_convex")))
    assert {f"{name}.png" for name in titles} == CHAPTER3_FILES | CONTOUR_FILES
    assert not [t for t in titles.values() if "Figure 3." in t]


def test_tuner_chattering_figure_is_the_logged_gamma(ch4_logs):
    corners = MembershipCorners(3.0, 200.0)
    top, bottom = figures.tuner_chattering_figure(ch4_logs, corners).axes
    np.testing.assert_array_equal(_line(top, "Γ1").get_ydata(), ch4_logs["gamma"][:, 0])
    np.testing.assert_array_equal(_line(bottom, "Γ2").get_ydata(), ch4_logs["gamma"][:, 1])
    assert "U_PID_F" in top.get_ylabel() and "U_PID_V" in bottom.get_ylabel()
    np.testing.assert_array_equal(_line(top, "Γ big = 200").get_ydata(), 200.0)


# --- formats ---

SIGNATURES = {"png": PNG_SIGNATURE, "svg": b"<?xml", "pdf": b"%PDF"}


@pytest.mark.parametrize("fmt", ["svg", "pdf"])
def test_the_run_writer_writes_the_chosen_format(ch4_logs, tmp_path, fmt):
    paths = figures.write_run_figures(ch4_logs, load_scenario("thesis_ch4"), tmp_path, fmt)
    assert {p.name for p in paths} == {n.replace(".png", f".{fmt}") for n in FUZZY_RUN_FILES}
    assert {p.name for p in tmp_path.iterdir()} == {p.name for p in paths}
    for path in paths:
        assert path.read_bytes().startswith(SIGNATURES[fmt]), path.name


def test_every_writer_takes_the_format(ch3_logs, ch4_logs, tmp_path):
    paths = figures.write_chapter3_figures(ch3_logs, WALL, tmp_path / "3", "svg")
    paths += figures.write_chapter4_figures(
        ch4_logs, ch3_logs, WALL, FuzzyTunerParameters(), tmp_path / "4", fmt="svg"
    )
    paths += figures.write_contour_figures(ch3_logs, WALL, tmp_path / "c", fmt="svg")
    assert paths and all(p.suffix == ".svg" for p in paths)
    with pytest.raises(ValueError, match="png, svg, pdf"):
        figures.write_run_figures(ch3_logs, load_scenario("thesis_ch3"), tmp_path, "jpeg")


def test_regenerate_writes_a_fuzzy_runs_figures_in_the_chosen_format(ch4_logs, tmp_path):
    scenario = load_scenario("thesis_ch4")
    write_log(tmp_path / "log.npz", ch4_logs)
    (tmp_path / "scenario.yaml").write_text(scenario_to_yaml(scenario))
    written = figures.regenerate(tmp_path, fmt="svg")
    assert {p.name for p in written} == {n.replace(".png", ".svg") for n in FUZZY_RUN_FILES}
    assert all(p.read_bytes().startswith(b"<?xml") for p in written)


# --- the diagram picture ---


@pytest.fixture(scope="module")
def fuzzy_build():
    return build_diagram(load_scenario("thesis_ch4"))


def _logger_node(dot: str) -> str:
    (line,) = [line for line in dot.splitlines() if "<B>logged_signals</B>" in line]
    return line


def test_diagram_picture_drops_unconnected_ports_and_names_the_logged_signals(fuzzy_build):
    drake = fuzzy_build.diagram.GetGraphvizString()
    dot = diagram_dot(fuzzy_build.diagram, fuzzy_build.layout)
    # The plant's unconnected ports, which Drake's own picture draws.
    for port in ("geometry_query", "WorldModelInstance_actuation", "contact_results"):
        assert port in drake and port not in dot
    # Its connected ones, and the logger's inputs by the logs' names.
    for port in ("actuation", "applied_generalized_force", ">state<"):
        assert port in dot
    logger = _logger_node(dot)
    for name in ("F_N", "tau_cmd", "u_pid", "gamma, gains"):  # the tuner's state holds both
        assert f">{name}<" in logger
    assert ">u1<" not in logger
    # Every edge ends at a port the picture shows.
    edges = [line.rstrip(";").split(" -> ") for line in dot.splitlines() if " -> " in line]
    assert len(edges) == len(fuzzy_build.diagram.connection_map())
    for end in (end for edge in edges for end in edge):
        node, port = end.split(":")[:2]
        (line,) = [line for line in dot.splitlines() if line.startswith(f"{node} [")]
        assert f'PORT="{port}"' in line


def test_diagram_picture_names_the_logger_inputs_from_a_list_or_their_sources(tmp_path):
    built = build_diagram(load_scenario("thesis_ch3"))  # one input per layout key
    names = list(built.layout)
    logger = _logger_node(diagram_dot(built.diagram, names))
    assert all(f">{name}<" in logger for name in names)
    unnamed = _logger_node(diagram_dot(built.diagram))
    assert ">wall.normal_contact_force<" in unnamed and ">F_N<" not in unnamed
    with pytest.raises(ValueError, match="logged names"):
        diagram_dot(built.diagram, names[:-1])
    written = write_diagram_picture(built.diagram, tmp_path, built.layout)
    assert written[0].read_text() == diagram_dot(built.diagram, built.layout)
    if len(written) > 1:  # Graphviz installed
        assert "F_N" in written[1].read_text() and "geometry_query" not in written[1].read_text()
