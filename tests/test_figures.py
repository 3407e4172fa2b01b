"""Figures of the thesis from small synthetic logs; the contour figures also from one
short simulated run on a disc."""

import math

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.contour import ContourSet
from matplotlib.quiver import Quiver, QuiverKey

from diagrams.build import simulate
from diagrams.metrics import contact_events, statistics_start
from diagrams.scenario import load_scenario
from diagrams.studies import figures
from systems.contour import Circle, as_surface
from systems.fuzzy_tuner import FuzzyTunerParameters, MembershipCorners
from systems.wall_line import WallLine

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
    "fig_rule_surface.png",
}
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
    y_ref = 0.2 + 0.01 * t  # m
    y = y_ref + 0.002 * np.sin(20 * t)  # m
    F_N = np.where(x > 0.5, 10.0 + 2.0 * np.sin(30 * t) + rng.normal(0, 0.1, n), 0.0)  # N
    q = np.column_stack([-0.17 + 0.05 * t, 1.47 - 0.1 * approach])  # rad
    tau = np.column_stack([5 * np.sin(7 * t), 3 * np.cos(5 * t)]) + rng.normal(0, 0.2, (n, 2))
    gamma_tau = np.vstack([np.abs(tau[0]), np.abs(np.diff(tau, axis=0))]).cumsum(axis=0)
    logs = {
        "t": t,
        "q": q,
        "x": x,
        "y": y,
        "y_ref": y_ref,
        "F_N": F_N,
        "F_ref": np.full(n, 10.0),
        "tau": tau,  # N·m
        "u_pid": rng.normal(0, 1, (n, 2)),  # N
        "e_s": y_ref - y,
        "k_V": np.full(n, 1.5),
        "k_F": np.full(n, 1.5),
        "gamma_tau": gamma_tau,
    }
    if fuzzy:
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
        (lambda logs: figures.joint_torques_figure(logs, "3.2.5"), "Figure 3.2.5:", ["[N·m]"]),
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
    (ax,) = figure.axes
    assert unit in ax.get_ylabel()
    if quantity == "force":
        expected_fuzzy = ch4_logs["F_ref"] - ch4_logs["F_N"]
        expected_constant = ch3_logs["F_ref"] - ch3_logs["F_N"]
    else:
        expected_fuzzy = ch4_logs["y_ref"] - ch4_logs["y"]
        expected_constant = ch3_logs["y_ref"] - ch3_logs["y"]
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
    s_all = (logs["y_ref"] - logs["e_s"])[contact]
    s_arrows = np.sort((logs["y_ref"] - logs["e_s"])[samples])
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
    np.testing.assert_array_equal(actual.get_xdata(), (ch3_logs["y_ref"] - ch3_logs["e_s"])[after])
    np.testing.assert_array_equal(actual.get_ydata(), ch3_logs["F_N"][after])
    np.testing.assert_array_equal(_line(top, "reference").get_ydata(), ch3_logs["F_ref"][after])
    assert top.get_xlabel() == figures.S_LABEL
    np.testing.assert_array_equal(_line(bottom, "actual").get_xdata(), ch3_logs["t"])
    assert "[s]" in bottom.get_xlabel()


def test_force_along_the_disc_is_against_a_continuous_s(disc_run):
    logs, _ = disc_run
    s = figures.force_along_contour_figure(logs).axes[0].get_lines()[0].get_xdata()
    np.testing.assert_array_equal(s, (logs["y_ref"] - logs["e_s"])[_after_first_contact(logs)])
    # The tip lands behind the disc's start, at s < 0 (a circle's s is in [−πR, πR)), and
    # s runs on without a jump of a turn there.
    assert s.min() < 0.0
    assert np.max(np.abs(np.diff(s))) < 1e-3  # m per 2 ms sample


def test_tangential_error_is_e_s_against_s_from_first_contact(ch3_logs, disc_run):
    (ax,) = figures.tangential_error_figure(ch3_logs).axes
    after = _after_first_contact(ch3_logs)
    (line,) = ax.get_lines()[:1]
    np.testing.assert_array_equal(line.get_ydata(), ch3_logs["e_s"][after])
    np.testing.assert_array_equal(line.get_xdata(), (ch3_logs["y_ref"] - ch3_logs["e_s"])[after])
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
