"""The first diagram: a constant push brings the tool onto the wall and settles there."""

import numpy as np
import pytest

from contour_tracking.diagrams.push_to_wall import PushScenario, simulate_push


@pytest.fixture(scope="module")
def push_logs():
    return simulate_push(PushScenario(push_force=35.0, duration=10.0))


def test_contact_is_made(push_logs):
    assert push_logs["F_N"].max() > 0.0
    assert push_logs["x"][0] == pytest.approx(0.47, abs=1e-12)  # started 3 cm off x = 0.5


def test_steady_normal_force_equals_the_push(push_logs):
    # Static balance of eq. 3.1.1 at rest: J_Mᵀ (F_push + F_wall) = 0, so F_N = push.
    late = push_logs["t"] > 5.0
    np.testing.assert_allclose(push_logs["F_N"][late], 35.0, rtol=0.01)
    # The spring alone holds it at rest: depth = 35 N / 1e5 N/m = 0.35 mm.
    assert push_logs["x"][-1] == pytest.approx(0.5 + 35.0 / 1e5, rel=1e-3)
