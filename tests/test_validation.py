"""Scenario validation: each catalogued bad input gets one clear line and exit code 2."""

import functools
from pathlib import Path

import pytest

from diagrams import catalogue
from diagrams.catalogue import BAD_INPUTS, BadInput, render_catalogue, try_bad_input
from diagrams.cli import main
from diagrams.outputs import EXIT_BAD_INPUT
from diagrams.scenario import ScenarioError, known_scenarios, load_scenario
from diagrams.studies.sweep import Sweep, SweepError, check_scenarios
from diagrams.validation import field_value, validate_scenario

CATALOGUE = Path(__file__).resolve().parents[1] / "docs" / "bad_inputs.md"


@functools.cache
def outcome(index: int) -> catalogue.Outcome:
    return try_bad_input(BAD_INPUTS[index], main)


@pytest.mark.parametrize(
    "index", range(len(BAD_INPUTS)), ids=[bad.description for bad in BAD_INPUTS]
)
def test_bad_input_gets_one_clear_line_and_exit_code_2(index):
    result = outcome(index)
    message = result.message.strip()
    assert result.exit_code == EXIT_BAD_INPUT, message
    assert message.startswith("error: ") and "\n" not in message, message
    assert "Traceback" not in message
    assert BAD_INPUTS[index].expected in message


def test_the_catalogue_covers_every_kind_of_bad_input():
    kinds = {bad.kind for bad in BAD_INPUTS}
    assert kinds == {"set", "yaml", "file", "name"} and len(BAD_INPUTS) >= 40
    assert len({bad.description for bad in BAD_INPUTS}) == len(BAD_INPUTS)


def test_docs_catalogue_is_up_to_date():
    fresh = render_catalogue([outcome(i) for i in range(len(BAD_INPUTS))])
    assert CATALOGUE.read_text() == fresh, "regenerate with `contour catalogue-errors`"


@pytest.mark.parametrize("name", known_scenarios())
def test_shipped_scenarios_validate_clean(name):
    validate_scenario(load_scenario(name))


def test_overrides_are_validated_together_not_one_by_one():
    # 1.5 ms plant steps fit the 3 ms period set next, not the 2 ms one in between.
    s = load_scenario(
        "thesis_ch3", ["plant=!UrdfPlant {time_step: 0.0015}", "controller.period=0.003"]
    )
    assert s.controller.period == 0.003
    # A whole number of steps up to rounding: 0.002 s is 20 steps of 0.1 ms.
    load_scenario("thesis_ch4", ["plant=!UrdfPlant {time_step: 0.0001}"])


def test_a_choice_not_made_is_not_checked():
    # friction.Fc1 has a rule, but !NoFriction has no Fc1 to check.
    load_scenario("thesis_ch3", ["friction=!NoFriction {}"])
    assert field_value(load_scenario("thesis_ch3"), "friction.Fc1") == 2.0


def test_a_sweep_reports_a_bad_grid_value_before_running():
    sweep = Sweep(scenario="thesis_ch3", grid={"wall.k_wall": [-1.0, 1e5]})
    with pytest.raises(SweepError, match=r"wall\.k_wall = -1\.0: must be >= 0 N/m"):
        check_scenarios(sweep)


def test_system_validators_keep_their_field_in_the_path():
    with pytest.raises(ScenarioError, match=r"^feedforward\.position_error_corners: small"):
        load_scenario("thesis_ch4", ["feedforward.position_error_corners.big=0.01"])


def test_catalogue_command_counts_and_fails_on_an_accepted_input(tmp_path, monkeypatch, capsys):
    accepted = BadInput("not bad at all", "set", ("duration=1",), "")
    monkeypatch.setattr(catalogue, "BAD_INPUTS", [BAD_INPUTS[0], accepted])
    assert main(["catalogue-errors", "--out", str(tmp_path)]) != 0
    out = capsys.readouterr()
    assert "2 bad inputs tried, 1 gave the clear error" in out.out
    assert "not clear: not bad at all: accepted" in out.err
    table = (tmp_path / "bad_inputs.md").read_text()
    assert "`error: arm.m1 = 0.0: must be > 0 kg`" in table
