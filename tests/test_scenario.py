"""Scenario loading: thesis files, overrides, and clear errors that name the field."""

import pytest

from contour_tracking.diagrams.scenario import (
    ConstantGains,
    Scenario,
    ScenarioError,
    apply_override,
    load_scenario,
    scenario_from_yaml,
    scenario_to_yaml,
)
from contour_tracking.systems.fuzzy_tuner import FuzzyTunerParameters
from contour_tracking.systems.task_frame import EstimatedFrame, KnownFrame


def test_thesis_ch3_is_the_tables_with_constant_gains():
    s = load_scenario("thesis_ch3")
    assert s.feedforward == ConstantGains(k_V=1.5, k_F=1.5)  # Table 3.2.1
    assert (s.controller.k_Pf, s.controller.k_If, s.controller.k_Df) == (2.0, 0.0, 0.1)
    assert (s.controller.k_Pv, s.controller.k_Iv, s.controller.k_Dv) == (1000.0, 100.0, 3.0)
    assert (s.wall.k_wall, s.wall.k_b_wall) == (1e5, 200.0)  # Table 3.2.3
    assert s.references.normal_force == 10.0 and s.references.distance == 0.05


def test_thesis_ch4_differs_from_ch3_only_in_the_feedforward():
    ch3, ch4 = load_scenario("thesis_ch3"), load_scenario("thesis_ch4")
    assert isinstance(ch4.feedforward, FuzzyTunerParameters)
    assert ch4.feedforward.initial_gains == [1.0, 1.0]
    ch4.feedforward = ch3.feedforward
    assert scenario_to_yaml(ch4) == scenario_to_yaml(ch3)


@pytest.mark.parametrize(
    "name", ["circle_convex", "circle_concave", "inclined_line", "sine_wall", "corner_fillet"]
)
def test_each_contour_ships_in_both_frame_modes_differing_only_in_the_frame(name):
    known, estimated = load_scenario(name), load_scenario(f"{name}_estimated")
    assert isinstance(known.controller.frame, KnownFrame)
    assert isinstance(estimated.controller.frame, EstimatedFrame)
    # Before contact the estimate holds the contour's normal at the start's closest point.
    at_start = known.wall.geometry().frame(*known.start.tip).normal
    assert estimated.controller.frame.approach_normal == pytest.approx(at_start, abs=1e-12)
    estimated.controller.frame = known.controller.frame
    assert scenario_to_yaml(estimated) == scenario_to_yaml(known)


def test_overrides_reach_nested_fields_and_union_choices():
    s = load_scenario("thesis_ch3", ["wall.k_wall=2e5", "start.tip=[0.46, 0.1]"])
    assert s.wall.k_wall == 2e5 and s.start.tip == [0.46, 0.1]
    s = apply_override(s, "feedforward=!FuzzyTunerParameters {learning_rate: 0.001}")
    assert s.feedforward.learning_rate == 0.001
    s = apply_override(s, "feedforward.gamma_corners.small=5")
    assert s.feedforward.gamma_corners.small == 5.0 and s.feedforward.gamma_corners.big == 200


def test_dumped_scenario_loads_back_identically():
    s = load_scenario("thesis_ch4", ["friction.Fc1=0.3"])
    text = scenario_to_yaml(s)
    assert scenario_to_yaml(scenario_from_yaml(text)) == text


@pytest.mark.parametrize(
    ("yaml_text", "message"),
    [
        (
            "wall: {k_wal: 1.0}",
            r"wall\.k_wal: unknown key; wall has: line, contour, k_wall, k_b_wall",
        ),
        ("walls: {}", r"walls: unknown key"),
        ("wall: {k_wall: stiff}", r"wall\.k_wall: expected float, got 'stiff'"),
        ("start: {elbow_sign: 0.5}", r"start\.elbow_sign: expected int, got 0\.5"),
        ("start: {tip: 0.47}", r"start\.tip: expected a list"),
        ("start: {tip: [0.4, x]}", r"start\.tip\[1\]: expected float"),
        ("simulator: {accuracy: [1]}", r"simulator\.accuracy: expected float"),
        ("feedforward: !Fuzzy {}", r"feedforward: unknown choice !Fuzzy"),
        ("feedforward: !ConstantGains {k_v: 1}", r"feedforward\.k_v: unknown key"),
        ("wall: [1, 2\n  k: 3", r"malformed YAML at line 2, column 4"),
    ],
)
def test_bad_yaml_names_the_field(yaml_text, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_yaml(yaml_text, source="test.yaml")


def test_unknown_scenario_lists_the_known_ones():
    with pytest.raises(ScenarioError, match=r"unknown scenario 'thesis_ch9'; known: .*thesis_ch3"):
        load_scenario("thesis_ch9")


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(str(tmp_path / "nope.yaml"))


def test_bad_override_is_named():
    with pytest.raises(ScenarioError, match=r"override 'wall\.k_wall': expected key\.path=value"):
        apply_override(Scenario(), "wall.k_wall")
    with pytest.raises(ScenarioError, match=r"wall\.k_walll: unknown key"):
        apply_override(Scenario(), "wall.k_walll=3")
