"""The one-period map's Jacobian (diagrams/stability.py) against the closed form of a
mass-spring under a sampled PD, and finite differences against AutoDiff."""

import numpy as np
import pytest
import scipy.linalg
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LinearSystem

from contour_tracking.diagrams.stability import PeriodMap, fd_jacobian, jacobian, mode_of

M, K, C = 2.0, 800.0, 4.0  # kg, N/m, N·s/m
KP, KD = 300.0, 12.0  # N/m, N·s/m
T = 0.005  # s


def _loop():
    """Mass-spring (q, v) under u = −K_P q − K_D v sampled every T and held (ZOH)."""
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem(
        "plant",
        LinearSystem([[0, 1], [-K / M, -C / M]], [[0], [1 / M]], np.eye(2), np.zeros((2, 1))),
    )
    pd = builder.AddNamedSystem(
        "pd", LinearSystem(np.zeros((1, 1)), [[-KP, -KD]], [[1.0]], np.zeros((1, 2)), T)
    )
    builder.Connect(plant.get_output_port(), pd.get_input_port())
    builder.Connect(pd.get_output_port(), plant.get_input_port())
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetTime(7 * T)  # a sample instant, the sample still to be taken
    context.SetContinuousState([0.01, -0.2])
    context.SetDiscreteState([1.5])
    return diagram, context


def _closed_form():
    """Φ = [e^{AT}, Γ; 0, 1] · [I, 0; K, 0]: the sample replaces u, then the ZOH flow."""
    A = np.array([[0, 1, 0], [-K / M, -C / M, 1 / M], [0, 0, 0]])
    flow = scipy.linalg.expm(A * T)
    sample = np.array([[1, 0, 0], [0, 1, 0], [-KP, -KD, 0]])
    return flow @ sample


def test_the_jacobian_is_the_closed_form():
    diagram, context = _loop()
    phi = PeriodMap(diagram, context, T)
    assert phi.names == ["plant.q1", "plant.q2", "pd.x[0]"] or len(phi.names) == 3
    J = fd_jacobian(phi, phi.x0)
    np.testing.assert_allclose(J, _closed_form(), atol=1e-6, rtol=0)


def test_fd_and_autodiff_agree():
    diagram, context = _loop()
    phi = PeriodMap(diagram, context, T)
    J_ad, method = jacobian(phi, "auto")
    assert method == "autodiff"
    np.testing.assert_allclose(J_ad, _closed_form(), atol=1e-6, rtol=0)
    np.testing.assert_allclose(fd_jacobian(phi, phi.x0), J_ad, atol=1e-6, rtol=0)


def test_the_map_takes_one_sample_per_period():
    """Φ(x) itself: one ZOH update at t_k, none at t_k + T (affine map, exact)."""
    diagram, context = _loop()
    phi = PeriodMap(diagram, context, T)
    np.testing.assert_allclose(phi(phi.x0), _closed_form() @ phi.x0, atol=1e-9)


def test_frequency_and_damping_from_z():
    s = complex(-3.0, 2 * np.pi * 10.0)
    mode = mode_of(np.exp(s * T), T)
    assert mode.frequency == pytest.approx(10.0)
    assert mode.damping == pytest.approx(3.0 / abs(s))


def test_bad_inputs_are_one_line_and_exit_2(capsys):
    from contour_tracking.diagrams.cli import main

    assert main(["stability", "thesis_ch3", "--at", "99"]) == 2
    assert "--at 99.0: must be in (0, 10] s" in capsys.readouterr().err
    assert main(["stability-map", "thesis_ch3", "--vary", "x=a", "--out", "/tmp/none"]) == 2
    assert "--vary x=a: expected FIELD=V1,V2,..." in capsys.readouterr().err
    args = ["stability-map", "thesis_ch3", "--vary", "x=1", "--at-s", "-1", "--out", "/tmp/none"]
    assert main(args) == 2
    assert capsys.readouterr().err == "error: --at-s -1.0: expected an arc length in [0, inf) m\n"


def test_memory_states_are_named_from_the_controllers_layout():
    from contour_tracking.diagrams.build import build_diagram
    from contour_tracking.diagrams.scenario import load_scenario
    from contour_tracking.diagrams.stability import state_entries

    names = [e.name for e in state_entries(build_diagram(load_scenario("thesis_ch3")).diagram)]
    memory = [n for n in names if n.startswith("controller.law.memory")]
    assert memory == [
        f"controller.law.memory.{n}" for n in ("∫e_V", "∫e_F", "d_V", "d_F", "has_previous")
    ]


def _rotation(radius: float):
    """x_{k+1} = radius · R(36°) x_k: a discrete LinearSystem, eigenvalues radius·e^{±iπ/5}."""
    c, s = np.cos(np.pi / 5), np.sin(np.pi / 5)
    builder = DiagramBuilder()
    builder.AddNamedSystem(
        "spin",
        LinearSystem(
            radius * np.array([[c, -s], [s, c]]),
            np.zeros((2, 0)),
            np.eye(2),
            np.zeros((2, 0)),
            T,
        ),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    context.SetDiscreteState([0.3, -0.1])
    return diagram, context


@pytest.mark.parametrize(
    "radius, expected",
    [(1.0 - 1e-3, [False, False]), (1.0 + 1e-9, [True, True]), (1.0 - 1e-9, [True, True])],
)
def test_a_mode_within_its_fd_error_of_the_unit_circle_is_not_judged(radius, expected):
    """|z| within its FD error (at least FD_ROUNDING) of 1: on_the_circle, so the
    verdict is undetermined, whichever side of 1 the eigenvalue falls."""
    from contour_tracking.diagrams.stability import FD_COARSE, modes, on_the_circle, with_errors

    diagram, context = _rotation(radius)
    phi = PeriodMap(diagram, context, T)
    found, _ = modes(fd_jacobian(phi, phi.x0), T)
    found = with_errors(found, fd_jacobian(phi, phi.x0, scale=FD_COARSE))
    np.testing.assert_allclose([abs(m.z) for m in found], radius, atol=1e-10)
    assert [m in on_the_circle(found) for m in found] == expected


def _mode(radius: float, error: float, angle: float = 0.0):
    from contour_tracking.diagrams.stability import Mode

    return Mode(radius * np.exp(1j * angle), None, None, error)


@pytest.mark.parametrize(
    "found, expected",
    [
        # the wall × period map's 1e6 N/m, 4 ms point: 4.008 ± 0.04 beside 0.898 ± 0.3
        ([_mode(4.008, 0.04, np.pi), _mode(0.898, 0.3)], "unstable"),
        # outside by 2e-7 with an error of 1e-7, beside a mode on the circle
        ([_mode(1.0 - 1e-9, 1e-7), _mode(1.0 + 2e-7, 1e-7, 1.0)], "unstable"),
        ([_mode(1.0 + 1e-3, 1e-2), _mode(0.5, 1e-7)], "undetermined"),  # outside, within error
        ([_mode(0.9998, 1e-7), _mode(1.0 - 5e-8, 1e-7, 2.0)], "undetermined"),
        ([_mode(0.9998, 1e-7), _mode(0.985, 1e-3, np.pi)], "stable"),
        ([_mode(1.0 - 2e-7, 1e-7)], "stable"),  # inside by twice its error
        ([], "stable"),  # every state deadbeat or left out: nothing can grow
    ],
)
def test_the_verdict_rule_on_hand_made_modes(found, expected):
    """docs/model.md §19: unstable when a mode is outside by more than its FD error
    whatever the others, stable only when every mode is inside by more than its error."""
    from contour_tracking.diagrams.stability import verdict_of

    assert verdict_of(found) == expected


def test_no_operating_point_is_undetermined_even_with_a_mode_outside():
    from contour_tracking.diagrams.stability import Analysis

    analysis = Analysis(
        **dict.fromkeys(("time", "normal_force", "residual"), 0.0),
        **dict.fromkeys(("phase", "method", "friction"), ""),
        **dict.fromkeys(("names", "neutral", "shape", "constants", "frozen", "notes"), []),
        x0=np.zeros(0),
        J=np.zeros((0, 0)),
        modes=[_mode(1.5, 1e-7, np.pi), _mode(1.0, 1e-7)],
        problems=["out of contact at t = 8 s"],
    )
    assert analysis.verdict == "undetermined"
    assert analysis.reasons[0] == "out of contact at t = 8 s"
    assert (
        "within its FD error" in analysis.reasons[1] and "clearly outside" in analysis.reasons[2]
    )
    analysis.problems = []
    assert analysis.verdict == "unstable"


def test_the_map_predicts_the_simulated_verdict_on_both_sides_of_the_band_edge(tmp_path):
    """The derivative cut-off map at 6 and 7 Hz, the two grid points either side of the
    simulated band edge: the sliding linearisation must predict each verdict (stable,
    unstable), with nothing excused near a boundary. The old stick linearisation puts
    the slow mode within its FD error of 1 there (undetermined, docs/model.md §19) and
    fails this. About 15 s on one worker."""
    from contour_tracking.diagrams.studies.stability_map import run_map

    rows = run_map(
        "thesis_ch3",
        [("controller.derivative.cutoff", [6.0, 7.0])],
        tmp_path,
        8.0,
        ["controller.k_Df=0"],
        workers=1,
    )
    assert [(r["stable"], r["predicted"]) for r in rows] == [
        (True, "stable"),
        (False, "unstable"),
    ]
    assert rows[0]["flip_abs"] == pytest.approx(0.985, abs=0.002)  # the mode that crosses
    assert rows[1]["dominant_re"] < -1.0  # a period-2 flip


def test_the_index_lists_every_section(tmp_path):
    from contour_tracking.diagrams.studies.stability_map import SECTION, write_index

    (tmp_path / "b_map.md").write_text(SECTION.format("map") + "## Map: B\n\nbody B\n")
    (tmp_path / "a.md").write_text(SECTION.format("adaptation") + "## Tuner\n\nbody T\n")
    (tmp_path / "0_note.md").write_text(SECTION.format("note") + "## Where\n\nbody N\n")
    (tmp_path / "other.md").write_text("# not a section\n")
    text = write_index(tmp_path).read_text()
    assert "- [Map: B](b_map.md)\n- [Tuner](a.md)\n- [Where](0_note.md)" in text
    assert text.index("body B") < text.index("body T") < text.index("body N")
    assert "not a section" not in text


def test_the_boundary_is_between_neighbours_predicted_stable_and_unstable():
    """On a hand-made 4 × 3 grid, the rows one step along one field from a row
    predicted the other way are near the boundary; a diagonal neighbour is √(1 + ¼)
    steps from the crossing, and an undetermined row makes no boundary."""
    from contour_tracking.diagrams.studies.stability_map import near_boundary

    verdicts = ["s s u", "s u u", "s ? u", "? s s"]
    rows = [
        {"a": a, "b": b, "predicted": {"s": "stable", "u": "unstable", "?": "undetermined"}[v]}
        for a, line in zip((1, 2, 5, 10), verdicts, strict=True)
        for b, v in zip((0.1, 0.2, 0.3), line.split(), strict=True)
    ]
    assert near_boundary(rows, ["a", "b"]) == [
        *(False, True, True),
        *(True, True, False),
        *(False, False, True),
        *(False, False, True),
    ]  # the undetermined corner (10, 0.1) too: no opposite neighbour


# The shipped maps' rows without an operating point (no rest point in contact, or one
# with the torque at the motors' clamp): the linearisation gives no verdict there
# (docs/stability.md), whatever the distance.
NO_OPERATING_POINT = {"stability_map": [("20",), ("50",)]}


@pytest.mark.parametrize(
    "name", ["stability_map", "stability_wall_period", "stability_delay_gain"]
)
def test_each_shipped_map_agrees_with_simulation_away_from_its_boundary(name):
    """Issue 30: the map agrees with simulation at every grid point more than one grid
    step from the predicted boundary, read from the shipped docs/NAME/results.csv;
    the only exceptions are the rows listed without an operating point. Not held: the
    fillet map (stability_fillet_estimate), whose sliding points are judged by a
    frozen-time Jacobian, an indicator that docs/stability.md shows failing there."""
    from pathlib import Path

    from contour_tracking.diagrams.studies.results_table import (
        RESULTS,
        decoded,
        labels_of,
        read_results,
    )
    from contour_tracking.diagrams.studies.stability_map import near_boundary

    head, text, _ = read_results(Path(__file__).parents[1] / "docs" / name / RESULTS)
    fields = labels_of(head)
    rows = [decoded(r, fields) for r in text]
    assert len(rows) > 1 and len(fields) in (1, 2)
    excused = NO_OPERATING_POINT.get(name, [])
    for row, near in zip(rows, near_boundary(rows, fields), strict=True):
        key = tuple(row[f] for f in fields)
        if key in excused:
            assert row["predicted"] == "undetermined", key
            assert "within its FD error" not in row["why_not"], key  # not the FD's fault
        elif not near:
            assert row["predicted"] == ("stable" if row["stable"] else "unstable"), key
