"""The loop-limits study's checks (diagrams/studies/loop_limits.py) against closed forms."""

import math

import numpy as np
import pytest

from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies import loop_limits as ll

# The hybrid law's normal loop with k_Df = 0 is k_Pf·(k + k_b·s)/(Λ·s² + k_b·s + k).
PURE_P = ["controller.k_Df=0", "controller.k_Pf=2"]


def test_effective_masses_are_the_cartesian_inertia_along_n_and_t():
    scenario = load_scenario("thesis_ch3")
    normal, tangent = ll.effective_masses(scenario)
    J, M, n = ll._contact_jacobian_and_mass(scenario)
    Lambda = np.linalg.inv(J @ np.linalg.inv(M) @ J.T)
    t = np.array([-n[1], n[0]])
    assert tangent == pytest.approx(t @ Lambda @ t)
    # Along n: the inverse of the mobility n·Λ⁻¹·n, not n·Λ·n.
    assert normal == pytest.approx(1 / (n @ np.linalg.inv(Lambda) @ n))


@pytest.mark.parametrize("delay", [0, 1])
def test_the_force_loop_margin_matches_its_closed_form(delay):
    scenario = load_scenario("thesis_ch3", PURE_P)
    k, kb, T = scenario.wall.k_wall, scenario.wall.k_b_wall, scenario.controller.period
    mass, kp = ll.effective_masses(scenario)[0], 2.0
    # |kp·(k + jω·kb)|² = (k − Λω²)² + (ω·kb)²: a quadratic in ω².
    a, b, c = mass**2, kb**2 * (1 - kp**2) - 2 * k * mass, k**2 * (1 - kp**2)
    wc = math.sqrt((-b + math.sqrt(b * b - 4 * a * c)) / (2 * a))
    phase = math.atan2(wc * kb, k) - math.atan2(wc * kb, k - mass * wc**2)
    margin = math.pi + phase - wc * (delay + 0.5) * T
    [(w, pm)] = ll.loop_margins(scenario, delay, 0.0, "normal")
    assert w == pytest.approx(wc, rel=1e-4)
    assert pm == pytest.approx(margin, abs=1e-4)


def test_a_delay_past_the_margin_is_predicted_unstable():
    scenario = load_scenario("thesis_ch3", PURE_P)
    wc, _, samples = ll.delay_margin(scenario, "normal")
    assert 0 < samples < 1  # this loop's margin is below one sample
    assert ll.predicted_unstable(scenario, 0, 0.0) is None
    assert ll.predicted_unstable(scenario, 1, 0.0) == "normal"


def test_the_encoder_step_is_the_stiffness_times_half_a_count():
    scenario = load_scenario(
        "thesis_ch3",
        ["controller=!ImpedanceControllerParameters {}", "feedforward=!NoFeedforward {}"],
    )
    K, k = scenario.controller.stiffness_normal, scenario.wall.k_wall
    row = ll.normal_row(scenario)
    expected = K * np.sum(np.abs(row)) * (2 * math.pi / 4096) / 2 * k / (k + K)
    assert ll.encoder_force_step(scenario, 4096) == pytest.approx(expected)
