"""Figures of the thesis from small synthetic logs (no simulation)."""

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.contour import ContourSet

from diagrams.studies import figures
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
