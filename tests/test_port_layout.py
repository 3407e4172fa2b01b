"""The stacked layouts (systems/port_layout.py): each named port of NamedPorts carries
exactly its slice of the LeafSystem's one input and one state vector, for every built-in
controller and the tuner, so the names a reader sees are the signals the law uses."""

import numpy as np
import pytest

from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.admittance_controller import (
    AdmittanceController,
    AdmittanceControllerParameters,
)
from contour_tracking.systems.fuzzy_tuner import FuzzyFeedforwardTuner, FuzzyTunerParameters
from contour_tracking.systems.hybrid_controller import HybridController, HybridControllerParameters
from contour_tracking.systems.impedance_controller import (
    ImpedanceController,
    ImpedanceControllerParameters,
)
from contour_tracking.systems.parallel_controller import (
    ParallelController,
    ParallelControllerParameters,
)
from contour_tracking.systems.port_layout import (
    STACKED_INPUT,
    STACKED_STATE,
    Layout,
    NamedPorts,
    with_named_ports,
)
from contour_tracking.systems.task_frame import EstimatedFrame

WALL = load_scenario("circle_convex").wall.geometry()


def _controller(cls, params):
    return cls(l1=0.4, l2=0.28, wall=WALL, params=params)


LEAVES = {
    "hybrid": lambda: _controller(HybridController, HybridControllerParameters()),
    "hybrid estimated": lambda: _controller(
        HybridController, HybridControllerParameters(frame=EstimatedFrame())
    ),
    "impedance": lambda: _controller(ImpedanceController, ImpedanceControllerParameters()),
    "admittance": lambda: _controller(AdmittanceController, AdmittanceControllerParameters()),
    "parallel": lambda: _controller(ParallelController, ParallelControllerParameters()),
    "parallel estimated": lambda: _controller(
        ParallelController, ParallelControllerParameters(frame=EstimatedFrame())
    ),
    "tuner": lambda: FuzzyFeedforwardTuner(params=FuzzyTunerParameters()),
}


@pytest.mark.parametrize("name", list(LEAVES))
def test_each_named_input_is_its_slice_of_the_stacked_input(name):
    system = NamedPorts(LEAVES[name]())
    context = system.CreateDefaultContext()
    layout = system.leaf.input_layout
    assert [system.get_input_port(i).get_name() for i in range(system.num_input_ports())] == list(
        layout.names
    )
    for offset, (port_name, size) in enumerate(layout.entries):
        values = 100.0 * (offset + 1) + np.arange(size)  # distinct in every entry
        system.GetInputPort(port_name).FixValue(context, values)
    leaf_context = system.leaf.GetMyContextFromRoot(context)
    stacked = system.leaf.GetInputPort(STACKED_INPUT).Eval(leaf_context)
    for offset, (port_name, size) in enumerate(layout.entries):
        expected = 100.0 * (offset + 1) + np.arange(size)
        np.testing.assert_array_equal(stacked[layout.slice(port_name)], expected, port_name)


@pytest.mark.parametrize("name", [n for n in LEAVES if n != "tuner"])
def test_each_named_output_is_its_slice_of_the_state(name):
    system = NamedPorts(LEAVES[name]())
    context = system.CreateDefaultContext()
    layout = system.leaf.state_layout
    state = np.arange(layout.size, dtype=float) + 1.0
    context.SetDiscreteState(state)
    outputs = [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]
    assert outputs == list(system.leaf.split_outputs[STACKED_STATE][1])
    assert "memory" in layout.names and "memory" not in outputs  # the law's own, not shown
    for port_name in outputs:
        np.testing.assert_array_equal(
            system.GetOutputPort(port_name).Eval(context), state[layout.slice(port_name)]
        )
    assert ("task_frame" in outputs) == name.endswith("estimated")


def test_the_tuner_shows_its_own_outputs_by_name():
    system = NamedPorts(LEAVES["tuner"]())
    outputs = {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}
    assert outputs == {"feedforward_gains", "chattering", "tuner_state"}


def test_with_named_ports_wraps_only_a_stacked_leaf():
    leaf = LEAVES["hybrid"]()
    wrapped = with_named_ports(leaf)
    assert isinstance(wrapped, NamedPorts) and wrapped.leaf is leaf
    assert with_named_ports(wrapped) is wrapped


def test_a_layout_refuses_repeated_names_and_empty_entries():
    with pytest.raises(ValueError, match="distinct names"):
        Layout((("a", 1), ("a", 2)))
    with pytest.raises(ValueError, match="sizes ≥ 1"):
        Layout((("a", 0),))
    with pytest.raises(KeyError, match="'b' is not in the layout"):
        Layout((("a", 1),)).slice("b")
