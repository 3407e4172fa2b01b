"""The default integrator's accuracy on the thesis run, against a tightly converged run."""

from diagrams.accuracy import compare_to_tight
from diagrams.scenario import load_scenario


def test_thesis_ch4_default_integration_matches_a_tightly_converged_run():
    # The speed issue's bounds: speed must not be bought with accuracy.
    comparison = compare_to_tight(load_scenario("thesis_ch4"))
    assert comparison["samples"] == 5001
    assert comparison["F_N_rms"] < 0.05  # N
    assert comparison["y_rms"] < 1e-5  # m
