"""Every reported number of every shipped case, at the default accuracy, against a tightly
converged run (diagrams/accuracy.py), and the nine claims' verdicts with their margins."""

import numpy as np
import pytest

from contour_tracking.diagrams.accuracy import (
    TOLERANCES,
    Tolerance,
    compare_to_tight,
    quantities,
    tight,
)
from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import EFFORT_ROW, ROW
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.benchmark import shipped_cases
from contour_tracking.diagrams.studies.convergence import CHAPTERS, claims_row, compare_claims

CASES = shipped_cases()  # every shipped scenario and the baseline controllers


def test_every_row_column_and_metrics_number_has_a_tolerance():
    # The row is a projection of metrics.json: each of its columns is compared.
    for column in (*ROW, *EFFORT_ROW):
        name = ".".join(str(k) for k in column.path if not isinstance(k, int))
        assert name in TOLERANCES, column.name
    # And every number a fuzzy-tuned, estimated-frame run reports has one.
    fuzzy_estimated = load_scenario(
        "circle_convex_estimated", ["feedforward=!FuzzyTunerParameters {}", "duration=1.5"]
    )
    reported = quantities(simulate(fuzzy_estimated))
    assert {"tuner_gamma", "k_V_final", "u_pid_chattering", "normal_angle_error.rms"} <= set(
        reported
    )
    assert set(reported) <= set(TOLERANCES)


def test_a_tolerance_compares_words_exactly_numbers_within_bounds_and_paths_by_their_peak():
    assert not Tolerance("", exact=True).allows(4, 5)
    assert Tolerance("", absolute=0.1).allows([1.0, 2.05], [1.05, 2.0])
    assert not Tolerance("", absolute=0.1).allows([1.0, 2.2], [1.0, 2.0])
    assert not Tolerance("", relative=0.05).allows(1.06, 1.0)
    assert Tolerance("", relative=0.05).allows(None, None)
    assert not Tolerance("", relative=0.05).allows(None, 1.0)
    assert Tolerance("", absolute=0.1).allows(float("nan"), float("nan"))
    path = np.array([[0.0, 0.0], [50.0, 10.0], [100.0, 20.0]])
    # 4 off at a value of 10: 40 % there, but 4 % of the path's largest value, 100.
    assert Tolerance("", relative=0.05, path=True).allows(path + [0.0, 4.0], path)
    assert not Tolerance("", relative=0.05, path=True).allows(path + [0.0, 6.0], path)
    assert not Tolerance("", relative=0.05, path=True).allows(path[:2], path)


def test_drakes_default_accuracy_leaves_the_chattering_measures_unconverged():
    # The finding, which the tolerances must catch: at 1e-4, Γ of τ over the
    # window is several times its converged value on the thesis line (9.48 / 4.93 N·m at
    # base and elbow against 1.5 / 0.8 N·m), while the RMS errors agree.
    comparison = compare_to_tight(load_scenario("thesis_ch3", ["simulator.accuracy=1e-4"]))
    assert {"torque_chattering", "torque_gamma_late"} <= set(comparison["failures"])
    late = comparison["quantities"]["torque_gamma_late"]
    assert np.all(np.asarray(late["ours"]) > 3 * np.asarray(late["tight"]))
    assert comparison["quantities"]["normal_force_error.rms"]["holds"]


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
    comparison = compare_to_tight(coarse)
    assert comparison["F_N_rms"] > 0.05  # N
    assert "F_N_rms" in comparison["failures"]


@pytest.mark.slow  # 1.7–3.5 s each, 25 cases: 75 s of the file's 93 s alone
@pytest.mark.parametrize("name", list(CASES))
def test_each_shipped_case_reports_every_number_as_a_tight_run_does(name):
    # Every number within its tolerance (diagrams/accuracy.py, each with its reason), a
    # status and lift-offs equal, the trajectory within the speed issue's bounds.
    comparison = compare_to_tight(CASES[name])
    assert comparison["samples"] == round(CASES[name].duration / 0.002) + 1
    assert comparison["failures"] == []
    assert comparison["quantities"]["status"]["ours"] == "ok"


@pytest.mark.slow  # 2.7 s: both chapters' runs at the tight accuracy
def test_the_nine_claims_keep_their_verdicts_and_margins_at_a_tight_accuracy():
    scenarios = [load_scenario(name) for name in CHAPTERS]
    ours, reference = claims_row(*scenarios), claims_row(*(tight(s) for s in scenarios))
    assert len(ours["holds"]) == 9
    assert compare_claims(ours, reference) == [True] * 9
