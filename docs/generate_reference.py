"""The site's generated reference pages (docs/reference/generated/, rebuilt by conf.py at
every build, never committed): the scenario schema, the registered choices and the log
schema, each read from the code that defines it.

The scenario schema walks diagrams/scenario.py's Scenario and every choice of its union
fields (the registries' entries, plug-ins' included when they are installed or loaded).
Each field's row gives:

- its default, from the dataclass;
- its unit and description, from the field's comment in the dataclass's source, the one
  source of both: the comment on the field's line and the comment lines just above it.
  The unit is written `[unit]` anywhere in that comment, or is the first word of one of
  the line comment's comma- or semicolon-separated items when that word is a unit
  (`N/m`, `N·s/m`, `kg·m²`, `rad/s`, `1/s`; `–` for a dimensionless number or a name).
  The rest of the comment is the description. A field whose type is a struct or a
  choice of structs has no unit, only a description. Drake's SimulatorConfig, a C++
  struct with no Python source, is described in DRAKE_FIELDS below;
- its allowed range, from the checks themselves (systems/parameter_checks.py through
  diagrams/validation.py): the field is set far below and far above its default and the
  validation's "must be ..." for that field is what the row shows.

tests/test_schema_reference.py fails when a field lacks a unit or a description.
"""

import ast
import copy
import dataclasses
import inspect
import io
import re
import signal
import sys
import textwrap
import tokenize
import types
import typing
from pathlib import Path

from contour_tracking.diagrams import plugins
from contour_tracking.diagrams.log_schema import markdown_table
from contour_tracking.diagrams.scenario import Scenario
from contour_tracking.diagrams.typed_yaml import ScenarioError, field_types, is_struct
from contour_tracking.diagrams.validation import validate_scenario
from contour_tracking.systems.choices import APPROACH, CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.contour import CONTOURS

OUT = Path(__file__).with_name("reference") / "generated"
REGISTRIES = (CONTROLLERS, FEEDFORWARD, APPROACH, CONTOURS)

# Drake's SimulatorConfig (pydrake.systems.analysis), a C++ struct: unit, description.
DRAKE_FIELDS = {
    "integration_scheme": ("–", "Drake's integrator, by name (GetIntegrationSchemes())"),
    "max_step_size": ("s", "the integrator's largest step"),
    "accuracy": ("–", "the error-controlled integrator's target accuracy (relative)"),
    "use_error_control": ("–", "whether the integrator controls its error"),
    "start_time": ("s", "the simulation's start time"),
    "target_realtime_rate": ("–", "pace against wall time; 0 = as fast as possible"),
    "publish_every_time_step": ("–", "whether every step publishes"),
}

_ATOM = r"(?:kg|rad|Hz|deg|m|s|N|1)[²³ⁿ]?"
UNIT = re.compile(rf"^\(?{_ATOM}(?:[·/]\(?{_ATOM}\)?)*\)?$|^[–—]$")
BRACKETED = re.compile(r"\[([^\]]+)\]")


@dataclasses.dataclass
class FieldDoc:
    path: str  # as a scenario file or --set names it: wall.k_wall
    owner: str  # the dataclass (the choice's tag) that declares it
    type: str
    default: str
    unit: str  # "" for a struct or a choice of structs
    description: str
    allowed: str
    is_struct: bool


def _comments(cls) -> tuple[dict[int, str], list[str]]:
    """The class source's comments by line (1-based in the source), and its lines."""
    source = textwrap.dedent(inspect.getsource(cls))
    comments = {
        token.start[0]: token.string.lstrip("#").strip()
        for token in tokenize.generate_tokens(io.StringIO(source).readline)
        if token.type == tokenize.COMMENT
    }
    return comments, source.splitlines()


def field_comments(cls) -> dict[str, tuple[str, str]]:
    """Each field of a dataclass → (its line comment, the comment lines just above it)."""
    comments, lines = _comments(cls)
    (node,) = ast.parse("\n".join(lines)).body
    found = {}
    for statement in node.body:
        if not isinstance(statement, ast.AnnAssign):
            continue
        own = " ".join(
            comments[n] for n in range(statement.lineno, statement.end_lineno + 1) if n in comments
        )
        above, n = [], statement.lineno - 1
        while n >= 1 and lines[n - 1].strip().startswith("#"):
            above.insert(0, comments[n])
            n -= 1
        found[statement.target.id] = (own, " ".join(above))
    return found


def unit_and_description(own: str, above: str) -> tuple[str, str]:
    """The unit and the description of a field from its comments (the module's rules):
    a `[unit]` in the line comment, else in the lines above, else a leading unit word."""
    if BRACKETED.search(own):
        unit, own = _bracketed_unit(own)
    elif BRACKETED.search(above):
        unit, above = _bracketed_unit(above)
    else:
        unit, own = _leading_unit(own)
        if not unit:
            unit, above = _leading_unit(above)
    return unit, " ".join(part for part in (above, own) if part).strip()


def _bracketed_unit(comment: str) -> tuple[str, str]:
    found = BRACKETED.search(comment)
    rest = (comment[: found.start()] + comment[found.end() :]).strip(" ,;:")
    return found.group(1).strip(), rest


def _leading_unit(comment: str) -> tuple[str, str]:
    """The first unit that begins one of the comment's comma- or semicolon-separated
    items, and the comment without it; ("", comment) when none does."""
    items = re.split(r"[,;]\s+", comment)
    for i, item in enumerate(items):
        words = item.split()
        if words and UNIT.match(words[0].rstrip(":.")):
            rest = " ".join(words[1:]).strip(" ,;:")
            return words[0].rstrip(":."), ", ".join(
                [*items[:i], *([rest] if rest else []), *items[i + 1 :]]
            )
    return "", comment


def _type_name(annotation) -> str:
    if typing.get_origin(annotation) in (typing.Union, types.UnionType):
        return " | ".join(_type_name(a) for a in typing.get_args(annotation))
    if annotation is type(None):
        return "None"
    if typing.get_origin(annotation) is not None:
        return str(annotation).replace("typing.", "")
    return getattr(annotation, "__name__", str(annotation))


def _choices(annotation) -> list:
    args = typing.get_args(annotation) or (annotation,)
    return [a for a in args if is_struct(a)]


def _default_text(value) -> str:
    if is_struct(type(value)):
        return f"`!{type(value).__name__} {{}}`"
    return f"`{value!r}`"


def _probes(annotation, default) -> list:
    """Values far outside any range, of the field's type."""
    args = [a for a in typing.get_args(annotation) or (annotation,) if a is not type(None)]
    kind = typing.get_origin(args[0]) or args[0]
    if kind is bool:
        return []
    if kind is float:
        return [-1e30, 1e30]
    if kind is int:
        return [-1000, 0]
    if kind is str:
        return ["\u2400 not a name"]
    if kind is list:
        size = len(default) if isinstance(default, list) and default else 2
        inner = typing.get_args(args[0])
        if inner and inner[0] is float:
            return [[-1e30] * size, [1e30] * size]
    return []


def _set(root, path: list[str], value):
    scenario = copy.deepcopy(root)
    obj = scenario
    for name in path[:-1]:
        obj = getattr(obj, name)
    setattr(obj, path[-1], value)
    return scenario


class _SlowProbeError(Exception):
    """A probe the checks took longer than PROBE_SECONDS over."""


PROBE_SECONDS = 1.0
SLOW_PROBES: list[str] = []  # `path = value` whose check did not finish (a validation gap)


def _alarm(signum, frame):
    raise _SlowProbeError


def allowed_range(root, path: list[str], annotation, default) -> str:
    """What the checks say of the field at `path` of `root` set far out of range."""
    dotted, said = ".".join(path), []
    for probe in _probes(annotation, default):
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, PROBE_SECONDS)
        try:
            validate_scenario(_set(root, path, probe))
        except _SlowProbeError:
            SLOW_PROBES.append(f"{dotted} = {probe!r}")
        except ScenarioError as error:
            for e in error.errors:
                if e.path == dotted or e.path.startswith(f"{dotted}["):
                    text = f"{e.allowed} {e.unit}".strip() + e.note
                    if text not in said:
                        said.append(text)
        except (ArithmeticError, ValueError, TypeError):
            pass
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    return "; ".join(said) if said else "any"


def scenario_fields() -> list[FieldDoc]:
    """Every field of a scenario, each choice's own fields under its field's path."""
    rows: list[FieldDoc] = []

    def walk(defaults, root, path: list[str], done: set):
        cls = type(defaults)
        if cls in done:
            return
        done = done | {cls}
        if dataclasses.is_dataclass(cls):
            comments = field_comments(cls)
        else:  # Drake's C++ struct
            comments = {name: (f"[{u}] {d}", "") for name, (u, d) in DRAKE_FIELDS.items()}
        for name, annotation in field_types(cls).items():
            default = getattr(defaults, name)
            choices = _choices(annotation)
            own, above = comments.get(name, ("", ""))
            unit, description = unit_and_description(own, above)
            rows.append(
                FieldDoc(
                    path=".".join([*path, name]),
                    owner=cls.__name__,
                    type=_type_name(annotation),
                    default=_default_text(default),
                    unit="" if choices else unit,
                    description=description,
                    allowed=(
                        choices_text(choices)
                        if choices
                        else allowed_range(root, [*path, name], annotation, default)
                    ),
                    is_struct=bool(choices),
                )
            )
            for choice in choices:
                if isinstance(default, choice):
                    walk(default, root, [*path, name], done)
                else:
                    walk(choice(), _set(root, [*path, name], choice()), [*path, name], done)

    walk(Scenario(), Scenario(), [], set())
    return rows


def choices_text(choices) -> str:
    names = {c.parameters: c.name for registry in REGISTRIES for c in registry}
    return ", ".join(
        f"`!{c.__name__}`" + (f" ({names[c]})" if c in names else "") for c in choices
    )


def scenario_markdown() -> str:
    lines = [
        "| field | unit | default | allowed | description |",
        "|---|---|---|---|---|",
    ]
    owner_of = {}
    for row in scenario_fields():
        owner = "" if row.path.count(".") == 0 else row.owner
        key = (row.path, owner)
        if key in owner_of:
            continue
        owner_of[key] = row
        where = f"`{row.path}`" + (f" (`!{owner}`)" if owner else "")
        cells = [where, row.unit or "", row.default, row.allowed, row.description]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def registered_choices_markdown() -> str:
    """The registries' table (diagrams/plugins.py choices_table), headed."""
    return "| field | registered choices |\n|---|---|\n" + plugins.choices_table() + "\n"


def write(out: Path = OUT) -> list[Path]:
    """Writes the generated pages' tables into `out`; returns their paths."""
    plugins.load_installed()
    out.mkdir(parents=True, exist_ok=True)
    pages = {
        "scenario_fields.md": scenario_markdown(),
        "registered_choices.md": registered_choices_markdown(),
        "log_schema.md": markdown_table(),
    }
    for name, text in pages.items():
        (out / name).write_text(text, encoding="utf-8")
    return [out / name for name in pages]


if __name__ == "__main__":
    for path in write(Path(sys.argv[1]) if len(sys.argv) > 1 else OUT):
        print(path)
    for probe in SLOW_PROBES:
        print(f"the checks did not finish within {PROBE_SECONDS:g} s: {probe}")
