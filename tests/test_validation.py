"""Scenario validation: each catalogued bad input gets one clear line and exit code 2."""

import functools
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from contour_tracking.diagrams import catalogue
from contour_tracking.diagrams.catalogue import (
    BAD_INPUTS,
    BadInput,
    try_bad_input,
)
from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.scenario import (
    ScenarioError,
    apply_override,
    known_scenarios,
    load_scenario,
)
from contour_tracking.diagrams.studies.sweep import Sweep, SweepError, check_scenarios
from contour_tracking.diagrams.validation import validate_scenario
from contour_tracking.systems.analytic_arm import AnalyticScaraArm
from contour_tracking.systems.fuzzy_tuner import FuzzyFeedforwardTuner
from contour_tracking.systems.hybrid_controller import HybridController
from contour_tracking.systems.parameter_checks import ParameterError
from contour_tracking.systems.references import ContactReferences
from contour_tracking.systems.wall_contact import WallContact
from contour_tracking.systems.wall_line import WallLine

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
    assert kinds == {
        "set",
        "yaml",
        "file",
        "name",
        "urdf",
        "sweep",
        "ablate",
        "table",
        "scheduler",
        "benchmark",
        "tune",
        "identify",
    }
    assert kinds == set(catalogue.KINDS) and len(BAD_INPUTS) >= 100
    assert len({bad.description for bad in BAD_INPUTS}) == len(BAD_INPUTS)


STUDY_KINDS = {"sweep": "sweep", "ablate": "ablate", "table": "sweep", "scheduler": "sweep"}


def test_the_studies_inputs_are_tried_through_their_own_commands():
    """The files and arguments issue 16 names, each given to the command that reads it."""
    tried = {}
    for bad in BAD_INPUTS:
        if bad.kind in STUDY_KINDS or isinstance(bad.value, bytes):

            def recording(argv, kind=bad.kind):
                tried.setdefault(kind, set()).add(argv[0])
                return main(argv)

            assert try_bad_input(bad, recording).clear, bad.description
    assert tried == {"yaml": {"run"}, **{k: {c} for k, c in STUDY_KINDS.items()}}
    texts = [(b.kind, b.value) for b in BAD_INPUTS if isinstance(b.value, str)]
    for kind in ("sweep", "ablate"):  # names that would escape --out, and case twins
        for name in ("'../x'", "/tmp/x", "Stiff: [], stiff"):
            assert any(k == kind and name in text for k, text in texts), (kind, name)
    assert ("yaml", "") in texts and any(k == "sweep" and "? [1, 2]" in t for k, t in texts)
    assert any(b.kind == "yaml" and isinstance(b.value, bytes) for b in BAD_INPUTS)


def test_docs_catalogue_is_up_to_date(tmp_path):
    # In a process of its own, as the command writes it: a plug-in another test loaded
    # here (the identification's excitation) would add its name to the known lists.
    command = [sys.executable, "-m", "contour_tracking.diagrams.cli", "catalogue-errors"]
    subprocess.run([*command, "--out", str(tmp_path)], check=True, capture_output=True)
    fresh = (tmp_path / CATALOGUE.name).read_text()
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
    # The bad Fc1 goes with the Coulomb friction that the next override replaces.
    with pytest.raises(ScenarioError, match=r"^friction\.Fc1 = -1\.0: must be >= 0 N·m$"):
        load_scenario("thesis_ch3", ["friction.Fc1=-1"])
    load_scenario("thesis_ch3", ["friction.Fc1=-1", "friction=!NoFriction {}"])


def test_a_sweep_reports_a_bad_grid_value_before_running():
    sweep = Sweep(scenario="thesis_ch3", grid={"wall.k_wall": [-1.0, 1e5]})
    with pytest.raises(SweepError, match=r"wall\.k_wall = -1\.0: must be >= 0 N/m"):
        check_scenarios(sweep)


def test_system_validators_keep_their_field_in_the_path():
    c = r"feedforward\.position_error_corners"
    with pytest.raises(ScenarioError, match=rf"^{c}\.small = 0\.1: must be < {c}\.big = 0\.01$"):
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


def test_every_field_out_of_range_is_reported_not_only_the_first():
    with pytest.raises(ScenarioError) as info:
        load_scenario("thesis_ch3", ["arm.m1=0", "wall.k_wall=-5", "start.tip=[0.52, 0.35]"])
    assert [e.path for e in info.value.errors] == ["arm.m1", "wall.k_wall", "start.tip"]
    assert str(info.value) == (
        "arm.m1 = 0.0: must be > 0 kg (and 2 more: wall.k_wall = -5.0: must be >= 0 N/m; "
        "start.tip = [0.52, 0.35]: must be on the free side of the wall (it is 2 cm inside))"
    )
    # Through the CLI, still one line.
    both = BadInput("two bad fields", "set", ("arm.m1=0", "duration=0"), "(and 1 more: duration")
    assert try_bad_input(both, main).clear


def test_a_check_across_fields_waits_for_the_fields_it_reads():
    # With l1 out of range the reach of the arm means nothing: only l1 is reported.
    with pytest.raises(ScenarioError) as info:
        load_scenario("thesis_ch3", ["arm.l1=-0.4", "start.tip=[0.9, 0.35]"])
    assert [e.path for e in info.value.errors] == ["arm.l1"]


BUILDERS = {  # the system a field's parameters go to, from a scenario
    "arm": lambda s: AnalyticScaraArm(params=s.arm),
    "wall": lambda s: WallContact(l1=s.arm.l1, l2=s.arm.l2, params=s.wall),
    "friction": lambda s: AnalyticScaraArm(params=s.arm, friction=s.friction),
    "controller": lambda s: HybridController(
        l1=s.arm.l1, l2=s.arm.l2, wall=WallLine(), params=s.controller
    ),
    "references": lambda s: ContactReferences(params=s.references, start_tangential_position=0),
    "feedforward": lambda s: FuzzyFeedforwardTuner(params=s.feedforward),
}


@pytest.mark.parametrize(
    "override",
    [
        "arm.I2=-0.04",
        "wall.k_wall=-5",
        "wall.line=!ThesisLine {a: 0, b: 0}",
        "friction.velocity_scale=0",
        "controller.derivative.cutoff=.nan",
        "controller.torque_limits=[200]",
        "references.accel_time=10",
        "feedforward.gamma_corners.small=300",
        "feedforward.chattering=!ForgettingChattering {factor: 1.5}",
    ],
)
def test_a_system_and_the_scenario_check_say_the_same(override):
    field = override.split(".")[0]
    scenario = apply_override(load_scenario("thesis_ch4"), override)  # not validated
    with pytest.raises(ScenarioError) as in_scenario:
        validate_scenario(scenario)
    with pytest.raises(ParameterError) as in_system:
        BUILDERS[field](scenario)
    own_name = type(getattr(scenario, field)).__name__  # e.g. HybridControllerParameters
    assert str(in_system.value).startswith(f"{own_name}.")
    assert str(in_system.value).replace(own_name, field) == str(in_scenario.value)


def test_errors_survive_a_trip_to_a_worker_process():
    with pytest.raises(ScenarioError) as info:
        load_scenario("thesis_ch3", ["arm.m1=0", "duration=0"])
    back = pickle.loads(pickle.dumps(info.value))
    assert str(back) == str(info.value)
    assert [(e.path, e.value, str(e)) for e in back.errors] == [
        ("arm.m1", 0.0, "arm.m1 = 0.0: must be > 0 kg"),
        ("duration", 0.0, "duration = 0.0: must be > 0 s"),
    ]


def test_a_move_that_leaves_the_reach_is_refused():
    # The disc moved 15 cm further up: its top, where the move goes, is 0.68 m out
    # after 11 mm of arc ((0.501, 0.461) is 0.681 m from the base).
    overrides = ["wall.contour.centre=[0.6, 0.45]", "start.tip=[0.47, 0.45]"]
    with pytest.raises(ScenarioError, match=r"leaves it 0\.011 m into the move"):
        load_scenario("circle_convex", overrides)
    load_scenario("circle_convex", [*overrides, "references.distance=0.01"])  # 1 cm: inside
