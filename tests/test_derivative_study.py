"""The derivative study's stable band: found on hand-made rows, and the shipped default
cut-off inside the band docs/derivative_study.md reports."""

import re
from pathlib import Path

import pytest

from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.derivative_study import CUTOFFS, stable_band
from contour_tracking.systems.hybrid_controller import LowPassDerivative

DOCS = Path(__file__).resolve().parents[1] / "docs"


def rows(stable_ch3, stable_ch4=None):
    """A row per scenario and variant: stable at the given cut-offs [Hz] (chapter 4's
    default: chapter 3's), and stable without the derivative and with the raw difference,
    which must not count."""
    stable = {
        "thesis_ch3": set(stable_ch3),
        "thesis_ch4": set(stable_ch3 if stable_ch4 is None else stable_ch4),
    }
    out = []
    for scenario, cutoffs in stable.items():
        out += [
            {"scenario": scenario, "variant": v, "stable": True}
            for v in ("no derivative (k_Df = 0)", "raw difference")
        ]
        out += [
            {"scenario": scenario, "variant": f"{c:g} Hz", "stable": c in cutoffs} for c in CUTOFFS
        ]
    return out


def test_the_grid_holds_the_cut_offs_used_here():
    assert {1.0, 2.0, 3.0, 4.0, 6.0, 10.0, 15.0, 20.0, 50.0, 100.0} <= set(CUTOFFS)
    assert CUTOFFS == sorted(CUTOFFS)


def test_the_band_is_the_run_of_consecutive_stable_cut_offs():
    assert stable_band(rows({1.0, 2.0, 3.0, 4.0, 5.0, 6.0})) == (1.0, 6.0)


def test_a_cut_off_unstable_in_one_scenario_breaks_the_band():
    # 4 Hz is stable in chapter 3 only: the runs are 1-3 Hz and 5-6 Hz; 1-3 is wider.
    band = stable_band(rows({1.0, 2.0, 3.0, 4.0, 5.0, 6.0}, {1.0, 2.0, 3.0, 5.0, 6.0}))
    assert band == (1.0, 3.0)


def test_the_widest_run_is_measured_in_octaves_not_in_grid_points():
    # 1-4 Hz: four grid points, a factor 4; 20-100 Hz: three grid points, a factor 5.
    assert stable_band(rows({1.0, 2.0, 3.0, 4.0, 20.0, 50.0, 100.0})) == (20.0, 100.0)
    # 1-4 Hz against 10-15 Hz (a factor 1.5).
    assert stable_band(rows({1.0, 2.0, 3.0, 4.0, 10.0, 15.0})) == (1.0, 4.0)


def test_a_single_stable_cut_off_is_a_band_of_one():
    assert stable_band(rows({6.0})) == (6.0, 6.0)


def test_no_stable_cut_off_means_no_band_whatever_the_other_variants_do():
    assert stable_band(rows(set())) is None
    # Stable in each scenario, but never in both at one cut-off.
    assert stable_band(rows({1.0, 3.0}, {2.0, 4.0})) is None


def reported() -> tuple[str, tuple[float, float]]:
    text = (DOCS / "derivative_study.md").read_text()
    found = re.search(r"Stable in both scenarios: ([\d.]+) to ([\d.]+) Hz", text)
    assert found, "docs/derivative_study.md states no stable band"
    return text, (float(found[1]), float(found[2]))


def test_the_reported_band_is_the_band_of_the_reported_table():
    text, band = reported()
    lines = [line for line in text.splitlines() if line.startswith("| ")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    column = {name: head.index(name) for name in ("scenario", "variant", "stable")}
    table = []
    for line in lines[2:]:
        cells = [c.strip() for c in line.split("|")[1 : len(head) + 1]]
        table.append(
            {
                "scenario": cells[column["scenario"]],
                "variant": cells[column["variant"]],
                "stable": cells[column["stable"]] == "yes",
            }
        )
    assert {r["variant"] for r in table} >= {f"{c:g} Hz" for c in CUTOFFS}
    assert stable_band(table) == band


@pytest.mark.parametrize("where", ["default", "thesis_ch3", "thesis_ch4"])
def test_the_shipped_cut_off_lies_inside_the_reported_band(where):
    _, (low, high) = reported()
    if where == "default":
        cutoff = LowPassDerivative().cutoff
    else:
        cutoff = load_scenario(where).controller.derivative.cutoff
    assert low <= cutoff <= high
