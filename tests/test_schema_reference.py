"""The site's scenario reference (docs/generate_reference.py) is complete: every field of
a scenario, every registered choice's included, has a unit and a description read from
its dataclass's comments, and the page lists every field with its default and range."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location(
    "generate_reference", ROOT / "docs/generate_reference.py"
)
reference = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(reference)


def test_every_scenario_field_has_a_unit_and_a_description():
    rows = reference.scenario_fields()
    assert len(rows) > 150  # the thesis's fields and every registered choice's
    no_unit = [row.path for row in rows if not row.is_struct and not row.unit]
    no_description = [f"{row.path} (!{row.owner})" for row in rows if not row.description]
    assert no_unit == [], f"fields without a unit in their comment: {no_unit}"
    assert no_description == [], f"fields without a description: {no_description}"


def test_units_and_descriptions_are_read_from_the_comments():
    # The rules of the module's docstring, on the shapes the dataclasses use.
    assert reference.unit_and_description("N/m, spring on penetration depth", "") == (
        "N/m",
        "spring on penetration depth",
    )
    assert reference.unit_and_description("K_p, N·s/m, inner loop", "") == (
        "N·s/m",
        "K_p, inner loop",
    )
    assert reference.unit_and_description("[–] +1: q2 > 0", "") == ("–", "+1: q2 > 0")
    assert reference.unit_and_description("", "s, ramp from 0") == ("s", "ramp from 0")
    assert reference.unit_and_description("rule A: small E", "") == ("", "rule A: small E")


def test_the_page_gives_each_field_its_default_and_range():
    page = reference.scenario_markdown()
    assert "| `wall.k_wall` (`!WallParameters`) | N/m | `100000.0` | >= 0 N/m;" in page
    # A choice's fields appear under their field's path with the choice's tag.
    assert "`controller.stiffness_normal` (`!ImpedanceControllerParameters`)" in page
    assert "`feedforward` |  | `!ConstantGains {}` | `!ConstantGains` (constant)" in page
