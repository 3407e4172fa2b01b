"""The convergence table: where a number starts to hold, judged from the tightest run."""

from contour_tracking.diagrams.accuracy import TIGHT_ACCURACY
from contour_tracking.diagrams.studies.convergence import (
    ACCURACIES,
    _label,
    _scenario_section,
    converged_from,
)


def test_a_number_holds_from_the_loosest_accuracy_after_which_it_always_holds():
    # Holding at 1e-3 but not at 1e-4 does not count: from 1e-5 on it holds throughout.
    holds = {a: a != 1e-4 for a in ACCURACIES}
    assert converged_from(holds, bool) == 1e-5
    assert converged_from({a: a < 1e-4 or a == 1e-3 for a in ACCURACIES}, bool) == 1e-5
    assert converged_from({a: a == 1e-3 for a in ACCURACIES}, bool) is None


def test_a_scenario_holds_from_where_its_slowest_number_does():
    # Γ of τ 6 % off down to 1e-6 (outside its 5 %), the RMS error converged from 1e-3:
    # the scenario holds from where Γ does.
    runs = {
        a: {
            "normal_force_error.rms": 1.0,
            "torque_chattering": 2.0 * (1.06 if a >= 1e-6 else 1.0),
        }
        for a in ACCURACIES
    }
    text, start = _scenario_section("case", runs)
    assert start == max(a for a in ACCURACIES if a < 1e-6)
    assert "| torque_chattering | **2.12** |" in text
    assert _label(TIGHT_ACCURACY) == "1e-8" and _label(3e-7) == "3e-7"
