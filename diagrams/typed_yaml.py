"""Typed YAML: plain YAML text checked against a dataclass schema, then loaded by Drake.

The check comes first, so an unknown key or a wrong type is reported with the field's
path (`wall.k_wall`), not as an error from deep inside the YAML reader. A union field is
a choice made with a YAML tag (`!ConstantGains {}`); a key given twice is an error.
"""

import dataclasses
import re
import types
import typing
from pathlib import Path

import yaml
from pydrake.common.yaml import yaml_load_typed


class ScenarioError(ValueError):
    """A scenario that cannot be loaded, with the offending field's path in the message.

    `errors` holds every field out of its range (systems.parameter_checks.ParameterError,
    from diagrams/validation.py), the message starting with the first; it is empty when
    the file itself is wrong (an unknown key, a wrong type, malformed YAML).
    """

    def __init__(self, message: str, errors: list | tuple = ()):
        super().__init__(message)
        self.errors = list(errors)

    def __reduce__(self):  # to and from a sweep's worker processes, errors included
        return type(self), (str(self), self.errors)


class _Tagged(dict):
    """A YAML mapping with its `!Tag`, kept so the schema check can see union choices."""

    def __init__(self, tag: str, mapping: dict):
        super().__init__(mapping)
        self.tag = tag


class _TagKeepingLoader(yaml.SafeLoader):
    def construct_mapping(self, node, deep=False):
        """As SafeLoader's, but a key given twice is an error, not a silent overwrite."""
        seen = set()
        for key_node, _ in node.value if isinstance(node, yaml.MappingNode) else ():
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                mark = key_node.start_mark
                raise yaml.constructor.ConstructorError(None, None, f"duplicate key {key!r}", mark)
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


_TagKeepingLoader.add_multi_constructor(
    "!", lambda loader, suffix, node: _Tagged(suffix, loader.construct_mapping(node, deep=True))
)


def field_types(schema) -> dict[str, typing.Any]:
    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints[f.name] for f in dataclasses.fields(schema)}
    return {f.name: f.type for f in schema.__fields__}  # Drake's C++ config structs


def is_struct(schema) -> bool:
    return dataclasses.is_dataclass(schema) or hasattr(schema, "__fields__")


def _type_name(schema) -> str:
    return getattr(schema, "__name__", str(schema))


def _is_float(value) -> bool:
    """A number, or a string such as "1e5" (YAML 1.1 reads it as text; Drake converts it)."""
    if isinstance(value, bool):
        return False
    if isinstance(value, int | float):
        return True
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return isinstance(value, str)


def union_structs(schema) -> list:
    if typing.get_origin(schema) not in (typing.Union, types.UnionType):
        return []
    return [o for o in typing.get_args(schema) if is_struct(o)]


# Fields an older file may set that now live elsewhere: path → where, in one line.
MOVED_FIELDS = {
    "feedforward.period": (
        "the sample period is given once, as controller.period; the tuner, the sensor "
        "and the logger take it from there (remove this key)"
    ),
}


def _check(value, schema, path: str) -> None:
    """Raise ScenarioError if `value` (plain YAML data) does not fit `schema`.

    An untagged mapping for a union field is read as the union's first choice, as
    Drake's loader does (apply_override tags the current choice where it matters).
    """
    where = path or "the scenario"
    structs = union_structs(schema)
    if value is None and type(None) in typing.get_args(schema):
        return  # an optional choice left out (`contour: null`)
    if structs:
        tag = getattr(value, "tag", None)
        chosen = next((o for o in structs if o.__name__ == tag), None if tag else structs[0])
        if chosen is None:
            names = ", ".join(f"!{o.__name__}" for o in structs)
            raise ScenarioError(f"{where}: unknown choice !{tag}; allowed: {names}")
        return _check(value, chosen, path)
    options = typing.get_args(schema)
    if typing.get_origin(schema) in (typing.Union, types.UnionType):
        if value is None and type(None) in options:
            return
        return _check(value, next(o for o in options if o is not type(None)), path)
    if is_struct(schema):
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping of {_type_name(schema)} fields")
        if isinstance(value, _Tagged) and value.tag != schema.__name__:
            raise ScenarioError(
                f"{where}: unexpected tag !{value.tag}; {where} is a mapping of "
                f"{_type_name(schema)} fields, without a tag"
            )
        known = field_types(schema)
        for key, item in value.items():
            if key not in known:
                moved = MOVED_FIELDS.get(f"{path + '.' if path else ''}{key}")
                if moved:
                    raise ScenarioError(f"{path + '.' if path else ''}{key}: {moved}")
                fields = f"has: {', '.join(known)}" if known else "has no fields"
                raise ScenarioError(
                    f"{path + '.' if path else ''}{key}: unknown key; {where} {fields}"
                )
            _check(item, known[key], f"{path + '.' if path else ''}{key}")
        return
    if typing.get_origin(schema) is dict:
        if not isinstance(value, dict):
            raise ScenarioError(f"{where}: expected a mapping, got {value!r}")
        key_type, item_type = typing.get_args(schema)
        for key, item in value.items():
            _check(key, key_type, f"{where} key {key!r}")
            _check(item, item_type, f"{path}.{key}")
        return
    if typing.get_origin(schema) is list:
        if not isinstance(value, list):
            raise ScenarioError(f"{where}: expected a list, got {value!r}")
        for i, item in enumerate(value):
            _check(item, typing.get_args(schema)[0], f"{path}[{i}]")
        return
    ok = {
        float: _is_float,
        int: lambda v: isinstance(v, int) and not isinstance(v, bool),
        bool: lambda v: isinstance(v, bool),
        str: lambda v: isinstance(v, str),
    }[schema](value)
    if not ok:
        raise ScenarioError(f"{where}: expected {schema.__name__}, got {value!r}")


# Bounds on what a YAML document may be before anything is built from it: a scenario or
# study file is a few kilobytes and a few levels deep. An alias can make a small file
# expand to gigabytes (a "billion laughs"), so anchors and aliases are refused outright.
MAX_YAML_CHARACTERS = 1_000_000
MAX_YAML_DEPTH = 32


# YAML 1.1's sexagesimal numbers: `1:30` is 90 (a duration typed as minutes:seconds).
_SEXAGESIMAL = re.compile(r"[-+]?[0-9][0-9_]*(:[0-5]?[0-9])+(\.[0-9_]*)?")


def _refuse(source: str, node, problem: str):
    mark = node.start_mark
    at = f" at line {mark.line + 1}, column {mark.column + 1}"
    raise ScenarioError(f"{source}: {problem}{at}")


def _check_nodes(root, source: str) -> None:
    """Walks the composed document (iteratively): no aliases or merge keys, keys that
    are plain names, at most MAX_YAML_DEPTH levels."""
    seen, stack = set(), [(root, 1)]
    while stack:
        node, depth = stack.pop()
        if id(node) in seen:  # the composer hands out one node object per alias
            _refuse(source, node, "YAML aliases (*name) are not supported")
        seen.add(id(node))
        if depth > MAX_YAML_DEPTH:
            _refuse(source, node, f"nested deeper than {MAX_YAML_DEPTH} levels")
        if isinstance(node, yaml.MappingNode):
            for key, value in node.value:
                if key.tag == "tag:yaml.org,2002:merge":
                    _refuse(source, key, "YAML merge keys (<<) are not supported")
                if not isinstance(key, yaml.ScalarNode):
                    _refuse(source, key, "a key must be a plain name, not a list or a mapping")
                stack += [(key, depth + 1), (value, depth + 1)]
        elif isinstance(node, yaml.SequenceNode):
            stack += [(item, depth + 1) for item in node.value]
        elif node.style is None and _SEXAGESIMAL.fullmatch(node.value):
            _refuse(
                source,
                node,
                f"{node.value!r} reads as the base-60 number {yaml.safe_load(node.value)!r} "
                "in YAML 1.1 (write the number itself, or quote it)",
            )


def _parse_yaml(text: str, source: str):
    if len(text) > MAX_YAML_CHARACTERS:
        raise ScenarioError(
            f"{source}: {len(text)} characters; a YAML file here holds at most "
            f"{MAX_YAML_CHARACTERS}"
        )
    try:
        root = yaml.compose(text, Loader=_TagKeepingLoader)  # noqa: S506 (a SafeLoader)
        if root is not None:
            _check_nodes(root, source)
        return yaml.load(text, Loader=_TagKeepingLoader)  # noqa: S506 (a SafeLoader)
    except yaml.reader.ReaderError as error:  # a character YAML does not allow (NUL)
        line = text.count("\n", 0, error.position) + 1
        column = error.position - text.rfind("\n", 0, error.position)
        character = error.character if isinstance(error.character, int) else ord(error.character)
        raise ScenarioError(
            f"{source}: malformed YAML at line {line}, column {column}: the character "
            f"#x{character:04x}, which YAML does not allow"
        ) from None
    except yaml.YAMLError as error:
        mark = getattr(error, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(error, "problem", None) or str(error)
        raise ScenarioError(f"{source}: malformed YAML{at}: {problem}") from None
    except RecursionError:
        raise ScenarioError(f"{source}: nested deeper than {MAX_YAML_DEPTH} levels") from None
    except ScenarioError:
        raise
    except ValueError as error:  # Python reads no integer of more than 4300 digits
        digits = "integer string conversion" in str(error)
        problem = "a number of more than 4300 digits" if digits else str(error)
        raise ScenarioError(f"{source}: a value that cannot be read: {problem}") from None


def read_text(path) -> str:
    """A file's text, or a ScenarioError naming it: missing, not a file, too large for
    the YAML bounds above, or not UTF-8."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"file {str(path)!r} does not exist")
    size = path.stat().st_size
    if size > 4 * MAX_YAML_CHARACTERS:  # UTF-8 has at most 4 bytes a character
        raise ScenarioError(f"{path}: {size} bytes; too large for a scenario or study file")
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise ScenarioError(
            f"{path}: not UTF-8 text (byte 0x{data[error.start]:02x} at offset {error.start})"
        ) from None


def typed_from_yaml(text: str, schema, source: str, base=None, before=None):
    """An instance of the dataclass `schema` from YAML text, on top of `base` (default:
    schema()); any error is a ScenarioError naming `source` and the field's path.
    `before`, when given, is called with the parsed mapping before the schema check (a
    scenario's plug-ins are loaded there, so that their tags are known)."""
    raw = _parse_yaml(text, source)
    if raw is None:
        raise ScenarioError(f"{source}: empty: no YAML mapping of {_type_name(schema)} fields")
    if before is not None and isinstance(raw, dict):
        before(raw)
    try:
        _check(raw, schema, "")
    except ScenarioError as error:
        raise ScenarioError(f"{source}: {error}") from None
    try:
        return yaml_load_typed(schema=schema, data=text, defaults=base or schema())
    except Exception as error:  # the schema check above catches what it can name
        raise ScenarioError(f"{source}: {error}") from None


def typed_from_file(path, schema):
    """typed_from_yaml on a file, with a clear error when it is missing."""
    return typed_from_yaml(read_text(path), schema, source=str(path))
