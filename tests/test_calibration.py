"""The calibration's score, its admissibility rule and choice, the shared stability
criterion on synthetic logs, and the per-job worker on one real run."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics, stability, torque_smoothness
from contour_tracking.diagrams.scenario import (
    Scenario,
    apply_override,
    load_scenario,
    scenario_to_yaml,
)
from contour_tracking.diagrams.studies import calibration
from contour_tracking.systems.hybrid_controller import LowPassDerivative

# Chapter 3's text: F_N in [7.8, 12.9] N, y error in [−0.01, 0.01] m.
F_MIN, F_MAX, E_MIN, E_MAX = (
    "F_N_min [N]",
    "F_N_max [N]",
    "tangential_error_min [m]",
    ("tangential_error_max [m]"),
)
THESIS_NUMBERS = {F_MIN: 7.8, F_MAX: 12.9, E_MIN: -0.01, E_MAX: 0.01}


def test_the_thesis_numbers_themselves_score_zero():
    terms = calibration.score(THESIS_NUMBERS)
    assert terms["mismatch"] == pytest.approx(0.0, abs=1e-12)
    for k in THESIS_NUMBERS:
        assert terms[calibration.TERMS[k]] == pytest.approx(0.0, abs=1e-12)


def test_f_max_off_by_one_thesis_force_range_scores_one():
    # 12.9 + 5.1 N: one whole force range (12.9 − 7.8 N) too high, nothing else off.
    terms = calibration.score({**THESIS_NUMBERS, F_MAX: 18.0})
    assert terms["term_F_N_max"] == pytest.approx(1.0)
    assert terms["mismatch"] == pytest.approx(1.0)


def test_terms_are_squared_deviations_in_range_units():
    # F_min 2.55 N low (half of 5.1 N): 0.25; e_min 0.01 m high (half of 0.02 m): 0.25;
    # e_max 0.02 m high (one range): 1.
    terms = calibration.score({F_MIN: 5.25, F_MAX: 12.9, E_MIN: 0.0, E_MAX: 0.03})
    assert terms["term_F_N_min"] == pytest.approx(0.25)
    assert terms["term_F_N_max"] == pytest.approx(0.0, abs=1e-12)
    assert terms["term_tangential_error_min"] == pytest.approx(0.25)
    assert terms["term_tangential_error_max"] == pytest.approx(1.0)
    assert terms["mismatch"] == pytest.approx(1.5)


def test_a_diverged_run_or_one_without_a_window_scores_inf():
    diverged = calibration.score(THESIS_NUMBERS, diverged=True)
    assert diverged["mismatch"] == math.inf
    never_touched = calibration.score(dict.fromkeys(THESIS_NUMBERS))
    assert never_touched["mismatch"] == math.inf


def _row(Fc1, mismatch):
    return {"Fc1": Fc1, "Fc2": 0.0, "tip": [0.47, 0.2], "elbow_sign": 1, "mismatch": mismatch}


def test_choose_takes_the_lowest_finite_mismatch():
    rows = [_row(0.0, 2.0), _row(0.25, math.inf), _row(0.5, 0.3), _row(1.0, 0.7)]
    assert calibration.choose(rows)["Fc1"] == 0.5
    assert [r["Fc1"] for r in calibration.ranked(rows)] == [0.5, 1.0, 0.0, 0.25]


def test_choose_returns_none_when_every_run_diverged():
    assert calibration.choose([_row(0.0, math.inf), _row(1.0, math.inf)]) is None


def test_the_grid_is_every_combination_once_cut_off_included():
    grid = calibration.settings()
    # 6 Fc1 × 5 Fc2 × 3 tips × 2 elbow signs × 5 cut-offs.
    assert len(grid) == 900
    assert calibration.GRID["cutoff"] == [2.0, 3.0, 4.0, 5.0, 6.0]
    keys = {(s["Fc1"], s["Fc2"], tuple(s["tip"]), s["elbow_sign"], s["cutoff"]) for s in grid}
    assert len(keys) == len(grid)


def test_overrides_set_the_friction_start_pose_and_cut_off():
    setting = {"Fc1": 0.25, "Fc2": 0.8, "tip": (0.47, 0.35), "elbow_sign": -1, "cutoff": 5.0}
    scenario = load_scenario("thesis_ch3", calibration.overrides(setting))
    assert scenario.friction.Fc1 == 0.25 and scenario.friction.Fc2 == 0.8
    assert scenario.start.tip == [0.47, 0.35] and scenario.start.elbow_sign == -1
    assert scenario.controller.derivative == LowPassDerivative(cutoff=5.0)


# --- admissibility: stable, and stable at both neighbouring cut-offs -------------------

CUTOFFS = [2.0, 3.0, 4.0, 5.0, 6.0]


def _point(cutoff, stable, mismatch=1.0, Fc1=0.5):
    return {
        "Fc1": Fc1,
        "Fc2": 0.4,
        "tip": [0.47, 0.35],
        "elbow_sign": -1,
        "cutoff": cutoff,
        "stable": stable,
        "mismatch": mismatch,
    }


def _by_cutoff(rows):
    return {r["cutoff"]: r for r in calibration.mark_admissible(rows, CUTOFFS)}


def test_a_point_whose_neighbour_cut_off_is_unstable_is_refused():
    # Stable at 3-6 Hz, unstable at 2 Hz: 3 Hz is stable but on the band's edge.
    marked = _by_cutoff([_point(c, stable=c != 2.0) for c in CUTOFFS])
    assert not marked[3.0]["admissible"]
    assert marked[3.0]["refused"] == "unstable at 2 Hz"
    assert marked[4.0]["admissible"] and marked[5.0]["admissible"]
    assert marked[4.0]["refused"] is None
    assert not marked[2.0]["admissible"] and marked[2.0]["refused"] == "unstable"


def test_an_end_of_grid_cut_off_is_refused_even_when_stable():
    marked = _by_cutoff([_point(c, stable=True) for c in CUTOFFS])
    assert [marked[c]["admissible"] for c in CUTOFFS] == [False, True, True, True, False]
    assert marked[2.0]["refused"] == marked[6.0]["refused"] == "end of the cut-off grid"


def test_neighbours_are_taken_at_the_same_friction_and_pose_only():
    # At Fc1 = 0.5 only 4 Hz is stable (so nothing there is admissible), while at Fc1 = 1
    # everything is; the Fc1 = 1 runs must not vouch for the Fc1 = 0.5 ones.
    rows = [_point(c, stable=c == 4.0) for c in CUTOFFS]
    rows += [_point(c, stable=True, Fc1=1.0) for c in CUTOFFS]
    marked = calibration.mark_admissible(rows, CUTOFFS)
    half = {r["cutoff"]: r for r in marked if r["Fc1"] == 0.5}
    assert half[4.0]["refused"] == "unstable at 3 Hz and 5 Hz"
    assert not any(r["admissible"] for r in half.values())
    assert sum(r["admissible"] for r in marked if r["Fc1"] == 1.0) == 3


def test_a_missing_neighbour_counts_as_unstable():
    marked = _by_cutoff([_point(3.0, True), _point(4.0, True)])  # no 5 Hz run
    assert marked[4.0]["refused"] == "unstable at 5 Hz"


def test_the_choice_is_the_lowest_mismatch_among_admissible_points():
    # Mismatch 0.2 at 3 Hz (edge: 2 Hz unstable) beats 0.5 at 4 Hz and 0.7 at 5 Hz, and
    # 0.1 at 6 Hz (grid end) beats all; only 4 and 5 Hz are admissible, so 4 Hz wins.
    mismatch = {2.0: math.inf, 3.0: 0.2, 4.0: 0.5, 5.0: 0.7, 6.0: 0.1}
    rows = calibration.mark_admissible(
        [_point(c, stable=c != 2.0, mismatch=mismatch[c]) for c in CUTOFFS], CUTOFFS
    )
    assert calibration.choose_admissible(rows)["cutoff"] == 4.0
    assert calibration.choose(rows)["cutoff"] == 6.0  # the unconstrained best


def test_no_admissible_point_means_no_choice():
    rows = calibration.mark_admissible([_point(c, stable=c == 4.0) for c in CUTOFFS], CUTOFFS)
    assert calibration.choose_admissible(rows) is None


# --- the shared stability criterion (diagrams.metrics.stability) ------------------------


def _logs(F_N, dt=0.002):
    F_N = np.asarray(F_N, dtype=float)
    t = dt * np.arange(F_N.size)
    zeros = np.zeros_like(t)
    tau = np.zeros((t.size, 2))
    return {
        "t": t,
        "F_N": F_N,
        "F_ref": np.full_like(t, 10.0),
        "e_s": zeros,
        "tau": tau,
        "tau_cmd": tau,
    }


def _verdict(F_N, diverged=False):
    logs = _logs(F_N)
    return stability(logs, compute_metrics(logs), diverged=diverged)


# 10 s at 2 ms: 1 s off the wall, contact at t = 1 s, then 10 N.
APPROACH, CONTACT = 500, 4501


def test_steady_contact_is_stable():
    verdict = _verdict([0.0] * APPROACH + [10.0] * CONTACT)
    assert verdict == {"lost_contact": False, "force_std_last_2s": 0.0, "stable": True}


def test_leaving_the_wall_after_the_transient_is_not_stable():
    F_N = np.array([0.0] * APPROACH + [10.0] * CONTACT)
    F_N[APPROACH + 1000] = 0.0  # one sample off the wall at t = 3 s, well after 1.5 s
    verdict = _verdict(F_N)
    assert verdict["lost_contact"] and not verdict["stable"]
    assert verdict["force_std_last_2s"] == 0.0  # the end is steady: lost contact decides


def test_bouncing_at_first_contact_only_is_stable():
    F_N = np.array([0.0] * APPROACH + [10.0] * CONTACT)
    F_N[APPROACH + 10 : APPROACH + 15] = 0.0  # a 20 ms contact, 10 ms off, then it holds
    assert _verdict(F_N)["stable"]


def test_a_contact_that_held_then_lifts_off_is_lost():
    F_N = np.array([0.0] * APPROACH + [10.0] * CONTACT)
    F_N[APPROACH + 100] = 0.0  # 0.2 s after the landing: the bouncing had ended
    verdict = _verdict(F_N)
    assert verdict["lost_contact"] and not verdict["stable"]


def test_never_touching_counts_as_losing_the_wall():
    verdict = _verdict([0.0] * 5001)
    assert verdict["lost_contact"] and not verdict["stable"]


def test_a_large_late_oscillation_is_not_stable():
    # 10 ± 2 N square wave over the whole contact: std exactly 2 N > 1 N, never 0 N.
    ripple = 10.0 + 2.0 * np.where(np.arange(CONTACT) % 2 == 0, 1.0, -1.0)
    verdict = _verdict(np.concatenate([np.zeros(APPROACH), ripple]))
    assert not verdict["lost_contact"]
    assert verdict["force_std_last_2s"] == pytest.approx(2.0, rel=1e-3)
    assert not verdict["stable"]


def test_a_small_late_ripple_is_stable():
    # ±0.5 N: std 0.5 N < 1 N.
    ripple = 10.0 + 0.5 * np.where(np.arange(CONTACT) % 2 == 0, 1.0, -1.0)
    verdict = _verdict(np.concatenate([np.zeros(APPROACH), ripple]))
    assert verdict["force_std_last_2s"] == pytest.approx(0.5, rel=1e-3)
    assert verdict["stable"]


def test_a_diverged_run_is_not_stable_however_its_logs_look():
    verdict = _verdict([0.0] * APPROACH + [10.0] * CONTACT, diverged=True)
    assert not verdict["lost_contact"] and not verdict["stable"]


def test_worker_returns_the_metrics_of_the_same_run():
    overrides = ["friction.Fc1=0", "friction.Fc2=0", "start.tip=[0.47, 0.2]"]
    row = calibration.calibration_row(load_scenario("thesis_ch3", overrides))
    logs = simulate(load_scenario("thesis_ch3", overrides)).logs
    metrics = compute_metrics(logs)
    force, error = metrics["normal_force"], metrics["tangential_position_error"]
    assert row["status"] == metrics["status"] != "diverged"
    # The row's stability verdict is the shared criterion on the same logs.
    verdict = stability(logs, metrics)
    assert row["stable"] == verdict["stable"]
    assert row["F_N_std_last_2s [N]"] == pytest.approx(verdict["force_std_last_2s"], rel=1e-9)
    assert row[F_MIN] == pytest.approx(force["min"], rel=1e-9)
    assert row[F_MAX] == pytest.approx(force["max"], rel=1e-9)
    assert row[E_MIN] == pytest.approx(error["min"], rel=1e-9)
    assert row[E_MAX] == pytest.approx(error["max"], rel=1e-9)
    # The score is the formula on those numbers, each term in units of the thesis range.
    expected = (
        ((force["min"] - 7.8) / 5.1) ** 2
        + ((force["max"] - 12.9) / 5.1) ** 2
        + ((error["min"] + 0.01) / 0.02) ** 2
        + ((error["max"] - 0.01) / 0.02) ** 2
    )
    assert row["mismatch"] == pytest.approx(expected, rel=1e-9)


def test_the_scenario_files_and_the_defaults_are_the_calibrations_choice():
    # The calibrated values live in the defaults and the thesis scenario files, and the
    # run-time tools read nothing under docs/: rerunning the study with another outcome
    # fails here until both follow the choice it records.
    record = json.loads((Path(__file__).parent.parent / "docs/calibration.json").read_text())
    chosen = record["chosen"]
    # The study recorded is the grid in the code (the report states its size).
    assert record["stability_counts"]["runs"] == len(calibration.settings())
    # Scenario(): the defaults of diagrams/scenario.py and of the systems' parameters.
    scenarios = [("defaults", Scenario())]
    scenarios += [(name, load_scenario(name)) for name in ("thesis_ch3", "thesis_ch4")]
    for name, s in scenarios:
        ours = {
            "Fc1": s.friction.Fc1,
            "Fc2": s.friction.Fc2,
            "tip": s.start.tip,
            "elbow_sign": s.start.elbow_sign,
            "cutoff": s.controller.derivative.cutoff,
        }
        assert ours == {k: chosen[k] for k in ours}, name
        # The choice as the study states it, applied on top, changes no field.
        rerun = s
        for override in record["overrides"]:
            rerun = apply_override(rerun, override)
        assert scenario_to_yaml(rerun) == scenario_to_yaml(s), name


def test_a_point_whose_torques_chatter_is_refused():
    # Chapter 3 says "the control torques are smooth": a stable point that chatters is out.
    rows = [_point(c, stable=True) for c in CUTOFFS]
    rows[2]["smooth_torques"] = False  # 4 Hz
    marked = _by_cutoff(rows)
    assert marked[4.0]["refused"] == "torques chatter"
    assert marked[3.0]["admissible"] and marked[5.0]["admissible"]


def _gamma_logs(late_slope):
    t = np.arange(0.0, 4.0 + 1e-9, 0.002)
    # Γ of τ rises by 100 N·m over the first 0.5 s, then by late_slope N·m per second.
    gamma = np.where(t < 0.5, 200.0 * t, 100.0 + late_slope * (t - 0.5))
    return {"t": t, "gamma_tau": np.column_stack([gamma, gamma])}


def test_torque_smoothness_compares_growth_after_and_before_the_transient():
    metrics = {"window": [0.5, 4.0]}
    # After the window start Γ grows by late_slope·3.5 N·m against 100 N·m before it.
    smooth = torque_smoothness(_gamma_logs(late_slope=2.0), metrics)  # 7 N·m < 10 N·m
    assert smooth["smooth_torques"]
    assert smooth["torque_gamma_early"][0] == pytest.approx(100.0, abs=0.5)
    assert smooth["torque_gamma_late"][0] == pytest.approx(7.0, abs=0.01)
    assert not torque_smoothness(_gamma_logs(late_slope=4.0), metrics)["smooth_torques"]  # 14
