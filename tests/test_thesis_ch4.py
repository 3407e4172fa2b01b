"""The chapter 4 experiment end to end: the tuner moves the gains and cuts the force error."""

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario

# Without friction, and at a pose where the frictionless loop keeps contact (at the
# calibrated pose it bounces without friction: docs/calibration.md).
FRICTIONLESS = ["friction=!NoFriction {}", "start.tip=[0.47, 0.2]", "start.elbow_sign=1"]


@pytest.fixture(scope="module")
def ch4():
    scenario = load_scenario("thesis_ch4")
    return scenario, simulate(scenario).logs


@pytest.fixture(scope="module")
def frictionless_pair():
    ch3, ch4 = load_scenario("thesis_ch3", FRICTIONLESS), load_scenario("thesis_ch4", FRICTIONLESS)
    return (ch3, simulate(ch3).logs), (ch4, simulate(ch4).logs)


def test_gains_start_at_one_and_move(ch4):
    scenario, logs = ch4
    assert scenario.feedforward.initial_gains == [1.0, 1.0]  # figure 4.8
    assert logs["k_V"][0] == 1.0 and logs["k_F"][0] == 1.0
    # λ = 1e-4 per 2 ms sample: any rule but B moves a gain by ≥ 1e-4 per sample.
    assert abs(logs["k_F"][-1] - 1.0) > 1e-3
    assert logs["gamma"][-1, 0] > 0 and np.all(np.diff(logs["gamma"][:, 0]) >= 0)  # eq. 4.1


def test_force_gain_moves_with_the_sign_of_the_force_error(ch4):
    _, logs = ch4
    # eq. 4.2: k_F rises while F_ref − F_N > 0 and falls while it is < 0; its net change
    # has the sign of the error's time-weighted majority.
    error = logs["F_ref"] - logs["F_N"]
    net = np.sum(np.sign(error[1:])) * np.sign(logs["k_F"][-1] - 1.0)
    assert net > 0


def test_without_friction_fuzzy_tuning_removes_the_static_force_error(frictionless_pair):
    (ch3, logs3), (_, logs4) = frictionless_pair
    c, ref = ch3.controller, ch3.references.normal_force
    # With k_If = 0 the constant gains leave a static force error: F = (k_F + k_Pf)·ref /
    # (1 + k_Pf), so ref − F = −(k_F − 1)·ref / (1 + k_Pf) = −1.67 N for k_F = 1.5. The
    # tuner drives k_F toward 1, the value with no static error without friction, so its
    # RMS error after the transient must be well under half of that static error.
    static_error = abs((ch3.feedforward.k_F - 1) * ref / (1 + c.k_Pf))
    rms3 = compute_metrics(logs3)["normal_force_error"]["rms"]
    rms4 = compute_metrics(logs4)["normal_force_error"]["rms"]
    assert rms3 == pytest.approx(static_error, rel=0.1)
    assert rms4 < 0.5 * static_error
