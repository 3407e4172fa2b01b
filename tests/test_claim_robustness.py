"""The claim-robustness study: its tallies on verdicts given by hand, and one setting
judged by the worker against the report's own claims at the same setting."""

import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import claim_robustness as cr
from contour_tracking.diagrams.studies.calibration import overrides
from contour_tracking.diagrams.studies.claims import WINDOW_RULES, all_claims

LABEL = "rule"
# Three settings, four claims: claim 0 holds in 2 of 3, claim 1 in 1, claim 2 in 2,
# claim 3 in none; claims 0 and 1, and 1 and 2, never hold together; the settings hold
# 2, 1 and 2 claims.
RESULTS = [
    {"verdicts": {LABEL: [True, False, True, False]}},
    {"verdicts": {LABEL: [False, True, False, False]}},
    {"verdicts": {LABEL: [True, False, True, False]}},
]


def test_shares_by_hand():
    assert cr.shares(RESULTS, LABEL) == pytest.approx([2 / 3, 1 / 3, 2 / 3, 0.0])


def test_held_counts_by_hand():
    assert cr.held_counts(RESULTS, LABEL) == {1: 1, 2: 2}


def test_pairs_that_never_hold_together_by_hand():
    # claim 3 holds nowhere: listed on its own, not paired with every other claim
    assert cr.never_holding(RESULTS, LABEL) == [3]
    assert cr.never_together(RESULTS, LABEL) == [(0, 1), (1, 2)]


def test_admissible_settings_are_the_admissible_rows():
    calibration = {
        "grid": {"Fc1": [0, 1], "cutoff": [2, 3]},
        "rows": [
            {"Fc1": 0, "cutoff": 3, "admissible": True, "F_min": 9.0},
            {"Fc1": 1, "cutoff": 3, "admissible": False, "F_min": 8.0},
        ],
    }
    assert cr.admissible_settings(calibration) == [{"Fc1": 0, "cutoff": 3}]


def test_a_setting_is_judged_as_the_report_judges_it():
    setting = {"Fc1": 0.5, "Fc2": 0.2, "tip": [0.47, 0.35], "elbow_sign": -1, "cutoff": 3.0}
    scenarios = [load_scenario(n, overrides(setting)) for n in cr.CHAPTERS]
    row = cr.judge_setting(*scenarios)
    runs = [simulate(s).logs for s in scenarios]
    for label, rule in WINDOW_RULES:
        assert row[f"holds from {label}"] == [c.holds for c in all_claims(*runs, rule)], label
    assert row["status"] == "ok" and row["message"] == ""
