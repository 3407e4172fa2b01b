"""One error for a parameter outside its range, and the checks that make it.

Each parameters dataclass is `Checked`: its `errors(path)` lists a ParameterError for
every field outside its range, each field's path under `path`, and `validate()` raises
the first. The systems' constructors call `validate()` (path: the class's name); the
scenario check (diagrams/validation.py) collects `errors("controller")` and the like, so
both say the same, in one form:

    wall.k_wall = -5.0: must be >= 0 N/m

A check that reads another field names it in what is allowed
(`feedforward.gamma_corners.small = 300.0: must be < feedforward.gamma_corners.big =
200.0`). The checks of numbers refuse NaN and ±inf ("must be a finite number", or
"two finite numbers" for a pair), and a dataclass checks every number it holds, those
with no range by `finite` (tests/test_properties.py holds it to that).
"""

import math


class ParameterError(ValueError):
    """`path = value: must be <allowed> <unit><note>`, its parts kept as attributes."""

    def __init__(self, path: str, value, allowed: str, unit: str = "", note: str = ""):
        self.path, self.value = path, value
        self.allowed, self.unit, self.note = allowed, unit, note
        super().__init__(f"{path} = {value!r}: must be {allowed} {unit}".rstrip() + note)

    def __reduce__(self):  # pickled from its parts (a sweep's worker processes)
        return ParameterError, (self.path, self.value, self.allowed, self.unit, self.note)


class Checked:
    """A parameters dataclass that owns its checks."""

    def errors(self, path: str) -> list[ParameterError]:
        """Every field outside its range, with its path under `path`."""
        raise NotImplementedError

    def validate(self, path: str | None = None) -> None:
        """Raise the first of errors(path), path by default the class's name."""
        raise_first(self.errors(path or type(self).__name__))


def raise_first(errors: list[ParameterError]) -> None:
    if errors:
        raise errors[0]


def finite(path: str, value) -> list[ParameterError]:
    return [] if math.isfinite(value) else [ParameterError(path, value, "a finite number")]


def _bound(path, value, lower, strict, unit, note) -> list[ParameterError]:
    if not math.isfinite(value):
        return finite(path, value)
    if value > lower if strict else value >= lower:
        return []
    return [ParameterError(path, value, f"{'>' if strict else '>='} {lower:.12g}", unit, note)]


def positive(path: str, value, unit: str = "", note: str = "") -> list[ParameterError]:
    """value > 0."""
    return _bound(path, value, 0.0, True, unit, note)


def at_least(path: str, value, lower: float, unit: str = "", note: str = "") -> list:
    """value >= lower."""
    return _bound(path, value, lower, False, unit, note)


def non_negative(path: str, value, unit: str = "", note: str = "") -> list[ParameterError]:
    """value >= 0."""
    return at_least(path, value, 0.0, unit, note)


def at_most(path: str, value, upper: float, unit: str = "", note: str = "") -> list:
    """value <= upper."""
    if not math.isfinite(value):
        return finite(path, value)
    if value <= upper:
        return []
    return [ParameterError(path, value, f"<= {upper:.12g}", unit, note)]


def within(path: str, value, lower: float, upper: float, note: str = "") -> list:
    """lower <= value <= upper."""
    if not math.isfinite(value):
        return finite(path, value)
    if lower <= value <= upper:
        return []
    return [ParameterError(path, value, f"in [{lower:g}, {upper:g}]", note=note)]


def one_of(path: str, value, options: tuple, note: str = "") -> list[ParameterError]:
    if value in options:
        return []
    return [ParameterError(path, value, f"one of {', '.join(map(str, options))}", note=note)]


def pair(path: str, value, meaning: str) -> list[ParameterError]:
    """Two finite numbers, e.g. meaning "(x, y) in m"."""
    if len(value) == 2 and all(map(math.isfinite, value)):
        return []
    return [ParameterError(path, value, f"two finite numbers {meaning}")]


def torque_limits(path: str, limits) -> list[ParameterError]:
    """A controller's torque saturation: None (no saturation) or two finite values > 0
    [N·m], (base, elbow)."""
    if limits is None or (
        len(limits) == 2 and all(lim > 0.0 and math.isfinite(lim) for lim in limits)
    ):
        return []
    allowed = "None (no saturation) or two finite values > 0"
    return [ParameterError(path, limits, allowed, "N·m", " (base, elbow)")]
