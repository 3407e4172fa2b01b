"""Hostile or odd files end in one ScenarioError naming the file and the problem, fast,
before the typed loader sees them (diagrams/typed_yaml.py)."""

import time

import pytest

from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.sweep import load_sweep

BOMB = "\n".join(
    ['a: &a ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    + [
        f"{chr(98 + i)}: &{chr(98 + i)} [" + ", ".join([f"*{chr(97 + i)}"] * 9) + "]"
        for i in range(8)
    ]
    + ["duration: *i"]
)

CASES = {  # file text → the message's problem
    "a key that is a list": ("? [1, 2]\n: 3\n", "a key must be a plain name"),
    "a key that is a mapping": ("? {a: 1}\n: 3\n", "a key must be a plain name"),
    "a merge key": ("x: &b {k_wall: 2e5}\nwall:\n  <<: *b\n", "not supported"),
    "an alias bomb": (BOMB, "YAML aliases (*name) are not supported"),
    "deep nesting": ("wall: " + "[" * 200 + "]" * 200 + "\n", "nested deeper than 32 levels"),
    "very deep nesting": ("wall: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper than"),
    "a 5000-digit integer": ("duration: 1" + "0" * 5000 + "\n", "a number of more than 4300"),
    "an empty file": ("", "empty: no YAML mapping of Scenario fields"),
    "only a comment": ("# nothing here\n", "empty: no YAML mapping"),
}


@pytest.mark.parametrize("name", CASES)
def test_an_odd_scenario_file_gets_one_clear_error(tmp_path, name):
    """Fast in this process's CPU time, which a loaded machine's other work does not add to."""
    text, problem = CASES[name]
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    start = time.process_time()
    with pytest.raises(ScenarioError) as raised:
        load_scenario(str(path))
    assert time.process_time() - start < 2.0  # fails fast, nothing expanded
    message = str(raised.value)
    assert message.startswith(str(path)) and problem in message and "\n" not in message


def test_non_utf8_bytes_are_named_with_their_offset(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_bytes(b"wall:\n  k_wall: 1e5\n\xff\xfe\n")
    with pytest.raises(ScenarioError, match=r"not UTF-8 text \(byte 0xff at offset 20\)"):
        load_scenario(str(path))
    sweep = tmp_path / "sweep.yaml"
    sweep.write_bytes(b"scenario: thesis_ch3\n\xc3\x28\n")  # a study file too
    with pytest.raises(ScenarioError, match="not UTF-8 text"):
        load_sweep(sweep)


def test_a_huge_file_is_refused_by_its_size(tmp_path):
    path = tmp_path / "scenario.yaml"
    path.write_text("# " + "x" * 5_000_000 + "\n")
    with pytest.raises(ScenarioError, match="too large"):
        load_scenario(str(path))
