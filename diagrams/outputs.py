"""Writing a run's folder: logs, metrics, scenario, diagram picture. Files appear whole.

Every file is written to a temporary name in the same folder and renamed into place, so
an interrupted run never leaves a file that looks complete.
"""

import json
import os
import shutil
import subprocess
import tempfile
from importlib.metadata import version
from pathlib import Path

from diagrams.build import SimulationResult
from diagrams.log_schema import write_log
from diagrams.metrics import WALL_TIME, compute_metrics, metrics_row
from diagrams.scenario import Scenario, scenario_to_yaml

# Exit codes of the `contour` commands: bad input, and a run that diverged (its logs kept).
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # the shell's code for Ctrl-C


_UMASK = os.umask(0o022)
os.umask(_UMASK)  # read the process umask (setting it is the only way) and restore it


def atomic_write(path: Path, write) -> Path:
    """Calls write(temporary_path), then renames the temporary file to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def provenance() -> dict:
    """Versions that let a folder's figures be regenerated from the folder alone."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {
        "project_version": version("contour-tracking"),
        "git_commit": commit,
        "drake_version": version("drake"),
    }


LOGGED_SIGNALS = "logged_signals"  # the Multiplexer that bundles the logged signals (build)


def _logger_input_names(bundle, logged_names) -> list:
    """A name (or None) for each input of the logger bundle: `logged_names` one per
    input, or a mapping name → rows (a slice, or anything with `.rows`: BuiltDiagram.
    layout), each input named by the signals whose rows start in it ("gamma, gains")."""
    from collections.abc import Mapping
    from itertools import accumulate

    count = bundle.num_input_ports()
    if logged_names is None:
        return [None] * count
    if not isinstance(logged_names, Mapping):
        names = list(logged_names)
        if len(names) != count:
            raise ValueError(
                f"{len(names)} logged names for the {count} inputs of {LOGGED_SIGNALS}: pass "
                "one per input, or BuiltDiagram.layout (names by rows)"
            )
        return names
    offsets = list(accumulate((bundle.get_input_port(i).size() for i in range(count)), initial=0))
    rows = {name: getattr(v, "rows", v) for name, v in logged_names.items()}
    names = [[] for _ in range(count)]
    for name in sorted(rows, key=lambda n: rows[n].start):
        for i in range(count):
            if offsets[i] <= rows[name].start < offsets[i + 1]:
                names[i].append(name)
    return [", ".join(n) or None for n in names]


def diagram_dot(diagram, logged_names=None) -> str:
    """Graphviz DOT of `diagram`'s subsystems (not expanded), each with only its
    connected ports, and the connections between them.

    Drake's GetGraphvizString() draws every port (a MultibodyPlant's dozens) and names
    the logger bundle's inputs u0, u1, ...; here the bundle (LOGGED_SIGNALS) names each
    input by `logged_names` (see _logger_input_names; without them, by the output port
    that feeds it, "wall.normal_force_measured").
    """
    from html import escape

    from pydrake.systems.framework import InputPortIndex, OutputPortIndex

    systems = list(diagram.GetSystems())
    ids = {system.get_name(): f"s{k}" for k, system in enumerate(systems)}
    order = {system.get_name(): k for k, system in enumerate(systems)}
    # edges: (sort key, tail, head); inputs, outputs: (system name, port index) connected
    edges, inputs, outputs = [], set(), set()
    sources = {}  # (system name, input index) → "source.port"
    for (dst, i), (src, o) in diagram.connection_map().items():
        d, s = dst.get_name(), src.get_name()
        inputs.add((d, int(i)))
        outputs.add((s, int(o)))
        sources[(d, int(i))] = f"{s}.{src.get_output_port(int(o)).get_name()}"
        key = (order[s], int(o), order[d], int(i))
        edges.append((key, f"{ids[s]}:y{int(o)}:e", f"{ids[d]}:u{int(i)}:w"))
    exported = []  # the diagram's own ports, as plain nodes
    for k in range(diagram.num_input_ports()):
        node = f"in{k}"
        exported.append((node, diagram.get_input_port(k).get_name()))
        for dst, i in diagram.GetInputPortLocators(InputPortIndex(k)):
            inputs.add((dst.get_name(), int(i)))
            key = (-1, k, order[dst.get_name()], int(i))
            edges.append((key, node, f"{ids[dst.get_name()]}:u{int(i)}:w"))
    for k in range(diagram.num_output_ports()):
        node = f"out{k}"
        exported.append((node, diagram.get_output_port(k).get_name()))
        src, o = diagram.get_output_port_locator(OutputPortIndex(k))
        outputs.add((src.get_name(), int(o)))
        key = (order[src.get_name()], int(o), len(systems), k)
        edges.append((key, f"{ids[src.get_name()]}:y{int(o)}:e", node))

    lines = [
        "digraph diagram {",
        "rankdir=LR;",
        'node [shape=plaintext, fontname="Helvetica", fontsize=10];',
        f'label="{escape(diagram.get_name())}"; labelloc=t;',
    ]
    for system in systems:
        name = system.get_name()
        ins = [i for i in range(system.num_input_ports()) if (name, i) in inputs]
        outs = [o for o in range(system.num_output_ports()) if (name, o) in outputs]
        in_names = [system.get_input_port(i).get_name() for i in ins]
        if name == LOGGED_SIGNALS:
            given = _logger_input_names(system, logged_names)
            in_names = [given[i] or sources[(name, i)] for i in ins]
        kind = type(system).__name__.split("_[")[0]
        rows = [
            '<TR><TD COLSPAN="2" BGCOLOR="lightgrey">'
            f'<B>{escape(name)}</B><BR/><FONT POINT-SIZE="8">{escape(kind)}</FONT></TD></TR>'
        ]
        for r in range(max(len(ins), len(outs))):
            left = (
                f'<TD PORT="u{ins[r]}" ALIGN="LEFT">{escape(in_names[r])}</TD>'
                if r < len(ins)
                else '<TD BORDER="0"></TD>'
            )
            right = (
                f'<TD PORT="y{outs[r]}" ALIGN="RIGHT">'
                f"{escape(system.get_output_port(outs[r]).get_name())}</TD>"
                if r < len(outs)
                else '<TD BORDER="0"></TD>'
            )
            rows.append(f"<TR>{left}{right}</TR>")
        table = '<TABLE BORDER="0" CELLBORDER="1" CELLSPACING="0" CELLPADDING="3">'
        lines.append(f"{ids[name]} [label=<{table}{''.join(rows)}</TABLE>>];")
    for node, port in exported:
        lines.append(f'{node} [shape=box, style=rounded, label="{escape(port)}"];')
    # Sorted: connection_map's order is the systems' addresses, not the same every run.
    lines += [f"{tail} -> {head};" for _, tail, head in sorted(edges)]
    return "\n".join(lines) + "\n}\n"


def write_diagram_picture(diagram, out_dir: Path, logged_names=None) -> list[Path]:
    """diagram.dot, and diagram.svg when Graphviz's `dot` is installed.

    `diagram` is the built Drake Diagram, drawn by diagram_dot: only connected ports, the
    logger bundle's inputs named by `logged_names` (BuiltDiagram.layout, or one name per
    input). DOT text (Drake's GetGraphvizString(), the old call) is written as given.
    """
    dot_text = diagram if isinstance(diagram, str) else diagram_dot(diagram, logged_names)
    written = [atomic_write_text(out_dir / "diagram.dot", dot_text)]
    if shutil.which("dot"):
        svg = subprocess.run(
            ["dot", "-Tsvg"], input=dot_text, capture_output=True, text=True, check=True
        ).stdout
        written.append(atomic_write_text(out_dir / "diagram.svg", svg))
    return written


def write_run(result: SimulationResult, scenario: Scenario, out_dir: Path) -> dict:
    """log.npz, metrics.json and scenario.yaml; returns the metrics. metrics.json's `row`
    is the run's row as every study's table names it (diagrams.metrics.ROW)."""
    out_dir = Path(out_dir)
    atomic_write(out_dir / "log.npz", lambda tmp: write_log(tmp, result.logs))
    metrics = compute_metrics(result.logs, diverged=result.diverged is not None)
    simulated = float(result.logs["t"][-1]) if result.logs["t"].size else 0.0
    metrics.update(
        complete=result.complete,
        diverged=None if result.diverged is None else str(result.diverged),
        interrupted=result.interrupted,
        simulated_time=simulated,
        wall_clock_time=result.wall_time,
        real_time_factor=simulated / result.wall_time if result.wall_time > 0 else None,
        provenance=provenance(),
        row={**metrics_row(metrics), WALL_TIME: result.wall_time},
    )
    atomic_write_text(out_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    atomic_write_text(out_dir / "scenario.yaml", scenario_to_yaml(scenario))
    return metrics
