"""The estimated task frame (systems/task_frame.py): its pitfalls by hand, and the closed
loop on circle_convex against the known frame (issue 13's cases a-d)."""

import math

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.task_frame import EstimatedFrame, FrameEstimator

T = 0.002  # s


def _estimator(**params):
    return FrameEstimator(EstimatedFrame(**params), T)


def test_the_approach_normal_on_the_atan2_cut_is_filtered_unwrapped():
    # n̂ = (−1, 0) is at θ = π; a force a little below it measures −179°, not +181°:
    # the raw angles' average would swing the frame round to 0.
    estimator = _estimator(cutoff=5.0)
    theta = estimator.initial
    assert theta == pytest.approx(math.pi)
    measured = math.pi + math.radians(1.0)  # atan2 gives −179°
    F = 10.0 * math.cos(measured), 10.0 * math.sin(measured)
    theta = estimator.step(theta, *F, 0.0, 0.0)
    alpha = math.exp(-2 * math.pi * 5.0 * T)
    assert theta == pytest.approx(math.pi + (1 - alpha) * math.radians(1.0), abs=1e-12)


def test_no_frame_from_a_zero_or_sub_threshold_force():
    estimator = _estimator(force_threshold=3.0)
    assert estimator.step(1.0, 0.0, 0.0, 0.0, 0.01) == 1.0  # exactly zero force
    assert estimator.step(1.0, 2.9, 0.0, 0.0, 0.01) == 1.0  # 0.5 N noise stays under 3 N
    assert estimator.step(1.0, 3.0, 0.0, 0.0, 0.01) != 1.0


def test_friction_corrected_force_recovers_the_normal_by_hand():
    mu, v_s = 0.2, 1e-3
    estimator = _estimator(assumed_friction=mu, cutoff=1e6)  # α ≈ 0: the measurement itself
    theta = math.radians(160.0)
    n = np.array([math.cos(theta), math.sin(theta)])
    t = np.array([n[1], -n[0]])
    v = 0.01 * t  # sliding along t̂
    F = 10.0 * n - mu * 10.0 * math.tanh(0.01 / v_s) * t  # the wall's law with friction
    assert estimator.step(theta + 0.01, *F, *v) == pytest.approx(theta, abs=1e-6)
    # Uncorrected, F's direction is the normal turned by atan μ away from t̂ (against the
    # motion): θ + atan μ.
    uncorrected = _estimator(cutoff=1e6).step(theta + 0.01, *F, *v)
    assert math.degrees(uncorrected - theta) == pytest.approx(math.degrees(math.atan(mu)), 0.01)


def test_the_velocity_direction_has_three_guards():
    estimator = _estimator(source="velocity", cutoff=1e6, min_speed=0.005, max_turn=0.05)
    theta = math.pi  # n̂ = (−1, 0), t̂ = (0, 1)
    F = (-10.0, 0.0)
    assert estimator.step(theta, *F, -0.02, 0.0) == theta  # along n̂: the approach
    assert estimator.step(theta, *F, 0.0, 0.004) == theta  # slower than 5 mm/s
    big = 0.1  # rad, more than the gate
    assert estimator.step(theta, *F, 0.01 * math.sin(big), 0.01 * math.cos(big)) == theta
    small = 0.02
    turned = estimator.step(theta, *F, 0.01 * math.sin(small), 0.01 * math.cos(small))
    assert turned == pytest.approx(theta - small, abs=1e-6)  # t̂ turned right: n̂ too


def _run(*overrides):
    logs = simulate(load_scenario("circle_convex", list(overrides))).logs
    return logs, compute_metrics(logs)


@pytest.fixture(scope="module")
def known():
    return _run()


def test_a_frictionless_disc_force_estimate_tracks_the_known_run(known):
    logs, metrics = _run("controller.frame=!EstimatedFrame {cutoff: 5}")
    assert metrics["status"] == "ok"
    window = logs["t"] >= metrics["window"][0]
    difference = (logs["F_N"] - known[0]["F_N"])[window]
    assert np.sqrt(np.mean(difference**2)) < 0.05  # N
    assert metrics["normal_angle_error"]["rms"] < 0.5  # deg


def test_b_with_half_a_newton_of_sensor_noise():
    logs, metrics = _run(
        "controller.frame=!EstimatedFrame {cutoff: 2}", "sensor.noise_std=0.5", "sensor.seed=3"
    )
    assert metrics["status"] == "ok"
    assert metrics["normal_angle_error"]["rms"] < 1.5


def test_c_contact_friction_with_the_corrected_estimate():
    friction = "wall.friction_coefficient=0.2"
    _, corrected = _run(friction, "controller.frame=!EstimatedFrame {assumed_friction: 0.2}")
    _, uncorrected = _run(friction, "controller.frame=!EstimatedFrame {}")
    assert corrected["status"] == "ok"
    assert corrected["normal_angle_error"]["rms"] < 0.5
    # Uncorrected, the estimate tilts by up to atan μ = 11.3° while sliding.
    assert uncorrected["normal_angle_error"]["rms"] > 5.0
    assert abs(uncorrected["normal_angle_error"]["min"]) < math.degrees(math.atan(0.2)) + 0.5


def test_d_a_fast_small_disc_keeps_contact_with_a_10_hz_filter():
    # R = 0.02 m at 5 cm/s: v/R = 2.5 rad/s, 143° of arc.
    _, metrics = _run(
        f"wall.contour=!Circle {{centre: [0.52, 0.3], radius: 0.02, start_angle: {math.pi}}}",
        "references.cruise_speed=0.05",
        "references.accel_time=0.2",
        "controller.frame=!EstimatedFrame {cutoff: 10}",
    )
    assert metrics["status"] == "ok" and metrics["lift_offs_after_bouncing"] == 0
    assert metrics["normal_angle_error"]["rms"] < 1.0


def test_an_estimated_run_gets_the_frame_error_figure(tmp_path):
    from contour_tracking.diagrams.studies.figures import (
        frame_error_figure,
        write_chapter3_figures,
    )

    logs, _ = _run("controller.frame=!EstimatedFrame {}", "duration=1")
    (line,) = frame_error_figure(logs).axes[0].get_lines()
    np.testing.assert_array_equal(line.get_ydata(), logs["normal_angle_error"])
    scenario = load_scenario("circle_convex")
    written = write_chapter3_figures(logs, scenario.wall.geometry(), tmp_path)
    assert (tmp_path / "fig_frame_angle_error.png") in written
