"""The default integrator's accuracy on the shipped scenarios, against tightly converged runs."""

import pytest

from contour_tracking.diagrams.accuracy import compare_to_tight
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.benchmark import shipped_cases


def test_thesis_ch4_default_integration_matches_a_tightly_converged_run():
    # The speed issue's bounds: speed must not be bought with accuracy.
    comparison = compare_to_tight(load_scenario("thesis_ch4"))
    assert comparison["samples"] == 5001
    assert comparison["F_N_rms"] < 0.05  # N
    assert comparison["tip_rms"] < 1e-5  # m, |Δp|


def test_a_fixed_step_scheme_is_compared_with_a_tight_error_controlled_run():
    # Fixed-step second-order Runge-Kutta at the 2 ms sample: too coarse for the 1e5 N/m
    # wall, so the comparison must show it (0.79 N RMS over these 3 s). A reference run
    # at the same fixed step, as before this test, showed 0.
    coarse = load_scenario(
        "thesis_ch4",
        [
            "duration=3.0",
            "simulator.integration_scheme=runge_kutta2",
            "simulator.use_error_control=false",
            "simulator.max_step_size=0.002",
        ],
    )
    assert compare_to_tight(coarse)["F_N_rms"] > 0.05  # N


CASES = shipped_cases()  # every shipped scenario and the baseline controllers


@pytest.mark.parametrize("name", [n for n in CASES if n != "thesis_ch4"])
def test_each_benchmarked_case_holds_at_a_tight_accuracy(name):
    # Lift-offs and status are reported only if the integrator did not make them: the
    # same at 1e-7 accuracy (RK3) as at the default. The trajectory within the bounds too.
    comparison = compare_to_tight(CASES[name])
    assert comparison["verdicts"]["default"] == comparison["verdicts"]["tight"]
    assert comparison["verdicts"]["default"][0] == "ok"
    assert comparison["F_N_rms"] < 0.05  # N
    assert comparison["tip_rms"] < 1e-5  # m, |Δp|
