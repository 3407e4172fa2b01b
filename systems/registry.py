"""One registry per seam of the diagram: the controllers, the feedforward choices and the
contours (systems/choices.py and systems/contour.py hold the built-in entries).

A choice is its parameters' dataclass, whose class name is its YAML tag
(`controller: !ImpedanceControllerParameters {...}`), a registry name the studies use
(`impedance`) and the factory of its system. Everything that knows the set of choices
reads it here: the Scenario's unions (bound fields, below), build's dispatch, the
validation's "allowed" lists, `contour tune`'s search space and the benchmark's list.
A user's package adds entries the same way a built-in does (diagrams/plugins.py).
"""

import dataclasses
import typing
from collections.abc import Callable
from dataclasses import dataclass, field


class RegistryError(ValueError):
    """A choice that cannot be registered, or a lookup of one that is not."""


@dataclass(frozen=True)
class Choice:
    """One registered choice.

    name: the registry name (lowercase letters, digits, `_`), unique in its seam;
    parameters: its dataclass, its `__name__` the YAML tag, unique in its seam;
    factory: builds its system; the seam states the signature (systems/choices.py);
    gains: for a controller, the tunable fields → (low, high), the range `contour tune`
      searches log-uniformly;
    uses_feedforward: for a controller, whether it reads `feedforward_gains`;
    adds_torque: for a feedforward, whether it only adds a joint torque (its gains need
      no `feedforward_gains` input, so it fits any controller).
    """

    name: str
    parameters: type
    factory: Callable | None = None
    gains: dict[str, tuple[float, float]] = field(default_factory=dict)
    uses_feedforward: bool = False
    adds_torque: bool = False
    description: str = ""

    @property
    def tag(self) -> str:
        return self.parameters.__name__

    @property
    def source(self) -> str:
        """`module:Class` of the parameters: where the choice comes from."""
        return f"{self.parameters.__module__}:{self.parameters.__qualname__}"


def around_defaults(parameters: type, names: tuple[str, ...], span: float = 10.0) -> dict:
    """Each field of `names` → [default/span, default·span]: a log-uniform range centred
    on the parameters' own default."""
    defaults = parameters()
    return {n: (getattr(defaults, n) / span, getattr(defaults, n) * span) for n in names}


class Registry:
    """The choices of one seam, in registration order."""

    def __init__(self, seam: str, contract: str):
        self.seam = seam  # "controller", "feedforward", "contour"
        self.contract = contract  # what a choice's factory takes and returns
        self._choices: dict[str, Choice] = {}
        self._bound: list[tuple[type, str, tuple]] = []

    def __iter__(self):
        return iter(tuple(self._choices.values()))

    def __len__(self) -> int:
        return len(self._choices)

    def names(self) -> list[str]:
        return list(self._choices)

    def parameter_types(self) -> tuple[type, ...]:
        return tuple(c.parameters for c in self._choices.values())

    def union(self, *extra):
        """The parameter types as a typing Union (a scenario field's type), `extra`
        (e.g. type(None)) appended."""
        return typing.Union[(*self.parameter_types(), *extra)]  # noqa: UP007

    def register(self, choice: Choice) -> Choice:
        """Adds `choice`. The same entry again is a no-op, and the same class's entry from
        a module imported anew (importlib.reload, a Dask worker's upload_file) replaces
        the old one."""
        if not isinstance(choice, Choice):
            raise RegistryError(f"{self.seam}: {choice!r} is not a Choice")
        previous = self._choices.get(choice.name)
        if previous == choice:
            return choice
        if previous is not None and previous.source == choice.source:
            del self._choices[choice.name]
        if not dataclasses.is_dataclass(choice.parameters):
            raise RegistryError(
                f"{self.seam} {choice.name!r}: parameters {choice.parameters!r} must be a "
                "dataclass"
            )
        if not choice.name.replace("_", "a").isalnum() or choice.name != choice.name.lower():
            raise RegistryError(
                f"{self.seam} {choice.name!r}: a name is lowercase letters, digits and _"
            )
        for other in self._choices.values():
            if other.name == choice.name:
                raise RegistryError(
                    f"{self.seam} {choice.name!r}: already registered by {other.source}"
                )
            if other.tag == choice.tag:
                raise RegistryError(
                    f"{self.seam} {choice.name!r}: its tag !{choice.tag} is already "
                    f"{other.name!r}'s ({other.source})"
                )
        fields = {f.name for f in dataclasses.fields(choice.parameters)}
        unknown = sorted(set(choice.gains) - fields)
        if unknown:
            raise RegistryError(
                f"{self.seam} {choice.name!r}: gains {unknown} are not fields of {choice.tag}"
            )
        for gain, (low, high) in choice.gains.items():
            if not 0.0 < low < high:
                raise RegistryError(
                    f"{self.seam} {choice.name!r}: gain {gain} range ({low}, {high}) must "
                    "satisfy 0 < low < high"
                )
        self._choices[choice.name] = choice
        for owner, name, extra in self._bound:
            self._set_field_type(owner, name, extra)
        return choice

    def bind(self, owner: type, name: str, *extra) -> None:
        """Keeps the dataclass field `owner.name` typed as this registry's union (plus
        `extra`), now and after each registration: the YAML loader and the schema check
        then know every registered tag."""
        self._bound.append((owner, name, extra))
        self._set_field_type(owner, name, extra)

    def _set_field_type(self, owner: type, name: str, extra: tuple) -> None:
        union = self.union(*extra)
        owner.__dataclass_fields__[name].type = union
        owner.__annotations__[name] = union

    def by_name(self, name: str) -> Choice:
        choice = self._choices.get(name)
        if choice is None:
            raise RegistryError(
                f"unknown {self.seam} {name!r}; registered: {', '.join(self._choices)}"
            )
        return choice

    def for_parameters(self, params) -> Choice:
        """The choice whose parameters `params` is."""
        for choice in self._choices.values():
            if type(params) is choice.parameters:
                return choice
        tags = ", ".join(f"!{c.tag}" for c in self._choices.values())
        raise RegistryError(
            f"{self.seam}: !{type(params).__name__} is not registered; registered: {tags}"
        )
