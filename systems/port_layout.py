"""One stacked vector for several named signals, and the Diagram that shows their names.

A Python LeafSystem pays about 1 µs for each crossing into C++ (a port's Eval, a state
group's get_value or set_value), so the controllers and the tuner each read one stacked
input port and keep one discrete state vector. `Layout` says once which named signal
sits where in such a vector; `NamedPorts` wraps the LeafSystem in a Diagram whose ports
carry those names: a C++ Multiplexer joins the named inputs into the stacked one, a C++
Demultiplexer splits the state output into the named outputs. The rest of the diagram,
the tests and a reader see `arm_state`, `joint_torque_command` and so on, as before.

Measured alone with fixed inputs, before and after the change: the hybrid controller's
update took 20.6 µs with four input ports and four state groups, 6.8 µs stacked; the
logs of every shipped scenario stayed bit-identical.
"""

from dataclasses import dataclass

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Demultiplexer, Multiplexer

STACKED_INPUT = "inputs"  # the LeafSystem's one input port: its input_layout
STACKED_STATE = "state"  # a controller's state output port, split by NamedPorts


@dataclass(frozen=True)
class Layout:
    """Named signals end to end in one vector: ((name, size), …) in order. `labels`,
    ((name, (label, …)), …), names the elements of an entry (e.g. a controller's memory)
    for a reader of the vector; an entry without labels has name[i]."""

    entries: tuple[tuple[str, int], ...]
    labels: tuple[tuple[str, tuple[str, ...]], ...] = ()

    def __post_init__(self):
        names = [name for name, _ in self.entries]
        if len(set(names)) != len(names) or any(size < 1 for _, size in self.entries):
            raise ValueError(f"a layout needs distinct names and sizes ≥ 1: {self.entries}")
        sizes = dict(self.entries)
        if any(len(labels) != sizes.get(name) for name, labels in self.labels):
            raise ValueError(f"a layout's labels need one per element of an entry: {self.labels}")

    @property
    def size(self) -> int:
        return sum(size for _, size in self.entries)

    @property
    def sizes(self) -> list[int]:
        return [size for _, size in self.entries]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.entries)

    def element_names(self) -> list[str]:
        """One name per element: name (size 1), name.label, or name[i]."""
        labels = dict(self.labels)
        out = []
        for name, size in self.entries:
            if name in labels:
                out += [f"{name}.{label}" for label in labels[name]]
            else:
                out += [name] if size == 1 else [f"{name}[{i}]" for i in range(size)]
        return out

    def slice(self, name: str) -> slice:
        """Where `name` sits in the stacked vector."""
        start = 0
        for entry, size in self.entries:
            if entry == name:
                return slice(start, start + size)
            start += size
        raise KeyError(f"{name!r} is not in the layout {self.names}")


class NamedPorts(Diagram):
    """`leaf` with named ports: each entry of `leaf.input_layout` is an input port of
    that name (a Multiplexer feeds the leaf's one input); each output the leaf lists in
    `leaf.split_outputs`, {port name: (layout, names)}, is split by a Demultiplexer into
    output ports `names`, each its entry of the layout; every other output of the leaf
    is exported under its own name. The leaf is the subsystem named "law"; `leaf` gives
    it back (its context: `leaf.GetMyContextFromRoot(root_context)`).
    """

    def __init__(self, leaf):
        super().__init__()
        builder = DiagramBuilder()
        self.leaf = builder.AddNamedSystem("law", leaf)
        layout = leaf.input_layout
        inputs = builder.AddNamedSystem("inputs", Multiplexer(layout.sizes))
        builder.Connect(inputs.get_output_port(0), leaf.GetInputPort(STACKED_INPUT))
        for index, name in enumerate(layout.names):
            builder.ExportInput(inputs.get_input_port(index), name)
        split = getattr(leaf, "split_outputs", {})
        for port_name, (stacked, names) in split.items():
            parts = builder.AddNamedSystem(f"{port_name}_parts", Demultiplexer(stacked.sizes))
            builder.Connect(leaf.GetOutputPort(port_name), parts.get_input_port(0))
            for name in names:
                builder.ExportOutput(parts.get_output_port(stacked.names.index(name)), name)
        for index in range(leaf.num_output_ports()):
            port = leaf.get_output_port(index)
            if port.get_name() not in split:
                builder.ExportOutput(port, port.get_name())
        builder.BuildInto(self)


def with_named_ports(system):
    """`system` in NamedPorts if it has a stacked input (an `input_layout`), else itself."""
    stacked = hasattr(system, "input_layout") and system.HasInputPort(STACKED_INPUT)
    return NamedPorts(system) if stacked else system
