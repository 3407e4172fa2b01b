"""The controller contract (systems/controller_contract.py): every built-in controller
keeps it, each way of breaking it gets an error naming the port, and a user's own
controller plugs in through build_diagram, as the site's example shows."""

import re
from pathlib import Path

import numpy as np
import pytest
from pydrake.systems.framework import LeafSystem

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.scenario import Scenario, load_scenario
from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.controller_contract import (
    INPUTS,
    OPTIONAL_OUTPUTS,
    TORQUE,
    ControllerContractError,
    check_controller,
)
from contour_tracking.systems.port_layout import with_named_ports

# The site page that teaches it (docs/concepts/extending.md) holds the example block.
README = Path(__file__).resolve().parents[1] / "docs" / "concepts" / "extending.md"
T = 0.002


@pytest.mark.parametrize("choice", list(CONTROLLERS), ids=lambda c: c.name)
def test_every_built_in_controller_keeps_the_contract(choice):
    scenario = Scenario(controller=choice.parameters())
    system = with_named_ports(choice.factory(scenario))
    tuned = system.HasInputPort("feedforward_gains")  # the fuzzy tuner can drive it
    check_controller(system, period=scenario.controller.period, tuned=tuned)
    names = {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}
    assert names <= {spec.name for spec in INPUTS}
    assert system.GetOutputPort(TORQUE.name).size() == TORQUE.size
    for spec in OPTIONAL_OUTPUTS:
        if tuned or system.HasOutputPort(spec.name):
            assert system.GetOutputPort(spec.name).size() == spec.size
    # Every output is held state: sampled with a zero-order hold, no feedthrough.
    for i in range(system.num_output_ports()):
        assert not system.HasDirectFeedthrough(system.get_output_port(i).get_index())


class _Sampled(LeafSystem):
    """A zero-torque controller with configurable ports, for breaking the contract."""

    def __init__(self, inputs=(("arm_state", 4),), torque=2, period=T, continuous=False):
        super().__init__()
        for name, size in inputs:
            self.DeclareVectorInputPort(name, size)
        if torque:
            index = self.DeclareDiscreteState(torque)
            self.DeclareStateOutputPort("joint_torque_command", index)
            self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, lambda c, s: None)
        if continuous:
            self.DeclareContinuousState(1)


@pytest.mark.parametrize(
    ("system", "tuned", "message"),
    [
        (_Sampled(inputs=(("wrench", 3),)), False, "input 'wrench' is not in the contract"),
        (_Sampled(inputs=(("arm_state", 6),)), False, "input 'arm_state' has size 6"),
        (_Sampled(torque=0), False, "no output 'joint_torque_command'"),
        (_Sampled(torque=3), False, "output 'joint_torque_command' has size 3"),
        (_Sampled(period=0.01), False, "every controller.period = 0.002 s"),
        (_Sampled(continuous=True), False, "has continuous state"),
        (_Sampled(), True, "the fuzzy tuner needs output 'u_pid'"),
    ],
)
def test_a_broken_contract_names_the_port(system, tuned, message):
    with pytest.raises(ControllerContractError, match=re.escape(message)):
        check_controller(system, period=T, tuned=tuned)


def test_the_diagram_refuses_a_broken_controller():
    scenario = load_scenario("thesis_ch3", ["feedforward=!NoFeedforward {}"])
    with pytest.raises(ControllerContractError, match="input 'wrench'"):
        build_diagram(scenario, controller=_Sampled(inputs=(("wrench", 3),)))


def test_feedforward_without_an_input_for_it_is_refused():
    # thesis_ch3's constant gains would be silently dropped: say so instead.
    with pytest.raises(ControllerContractError, match=r"set feedforward=!NoFeedforward \{\}"):
        build_diagram(load_scenario("thesis_ch3"), controller=_Sampled())


def test_a_factory_or_a_system_is_accepted_and_logged():
    scenario = load_scenario("thesis_ch3", ["feedforward=!NoFeedforward {}", "duration=0.1"])
    for controller in (_Sampled(), lambda s: _Sampled(period=s.controller.period)):
        logs = simulate(scenario, build_diagram(scenario, controller=controller)).logs
        assert np.all(logs["tau_cmd"] == 0.0)  # the zero-torque controller's command
        assert "u_pid" not in logs and "k_F" not in logs  # it has neither
        assert logs["t"][-1] == pytest.approx(0.1)


def test_the_site_example_runs_and_presses_on_the_wall(capsys):
    text = README.read_text().split("<!-- example: own controller -->")[1]
    code = text.split("```python\n")[1].split("```")[0]
    namespace = {}
    exec(compile(code, "site example", "exec"), namespace)  # noqa: S102 (our docs)
    metrics = namespace["metrics"]
    # The PI loop holds the 10 N reference once the impact is over: its RMS error is a
    # small fraction of it, and the run keeps contact.
    assert metrics["status"] == "ok"
    assert metrics["normal_force_error"]["rms"] < 0.5
    assert "RMS force error" in capsys.readouterr().out
    # The hybrid controller does not run here: the PI's torque is what the plant got.
    assert namespace["result"].logs.keys().isdisjoint({"u_pid", "k_V", "gamma"})


def test_a_user_controller_reads_the_sensor_not_the_truth():
    # The site's PI controller, as a user writes it, reads normal_force_measured: the
    # sensor's reading. With sensor noise its force error grows; the log's F_N (the true
    # force) is never what it was given.
    text = README.read_text().split("<!-- example: own controller -->")[1]
    code = text.split("```python\n")[1].split("scenario = load_scenario")[0]
    namespace = {}
    exec(compile(code, "site example", "exec"), namespace)  # noqa: S102 (our docs)
    errors = {}
    for noise in (0.0, 0.5):
        scenario = load_scenario(
            "thesis_ch3",
            ["feedforward=!NoFeedforward {}", "duration=2", f"sensor.noise_std={noise}"],
        )
        built = build_diagram(scenario, controller=namespace["PIForceController"])
        logs = simulate(scenario, built).logs
        errors[noise] = logs["F_ref"] - logs["F_N"]
    assert not np.array_equal(errors[0.0], errors[0.5])
    # Noise of 0.5 N RMS on what the PI integrates moves the true force by a visible
    # amount after the first contact, not by rounding.
    window = slice(500, None)
    assert np.sqrt(np.mean((errors[0.5][window] - errors[0.0][window]) ** 2)) > 0.01
