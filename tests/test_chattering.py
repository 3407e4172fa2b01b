"""accumulate_chattering and chattering_of_samples against hand-computed eq. 4.1."""

import numpy as np
import pytest

from contour_tracking.systems.chattering import accumulate_chattering, chattering_of_samples


def test_accumulate_chattering_cumulative():
    # Γ = 2 + |−3 − 1| = 6
    assert accumulate_chattering(2.0, 1.0, -3.0) == pytest.approx(6.0)
    # no change in the signal: Γ unchanged
    assert accumulate_chattering(2.0, 1.5, 1.5) == pytest.approx(2.0)


def test_accumulate_chattering_forgetting():
    # 0.5·2 + |−3 − 1| = 5
    assert accumulate_chattering(2.0, 1.0, -3.0, forgetting=0.5) == pytest.approx(5.0)
    # forgetting 0: only the latest jump, |−3 − 1| = 4
    assert accumulate_chattering(2.0, 1.0, -3.0, forgetting=0.0) == pytest.approx(4.0)


def test_samples_accumulate_from_zero_by_hand():
    samples = [[1.0, -2.0], [4.0, -2.0], [-1.0, 1.0]]
    # Γ_0 = 0: the first sample has no previous one; then [0 + |4 − 1|, 0 + 0] = [3, 0];
    # [3 + |−1 − 4|, 0 + |1 + 2|] = [8, 3]
    np.testing.assert_allclose(chattering_of_samples(samples), [[0, 0], [3, 0], [8, 3]])


def test_samples_with_forgetting_by_hand():
    # Γ_0 = 0, Γ_k = 0.5·Γ_{k−1} + |u_k − u_{k−1}|, u = 2, 2, −2, −2:
    # Γ = 0, 0.5·0 + 0 = 0, 0.5·0 + 4 = 4, 0.5·4 + 0 = 2
    gamma = chattering_of_samples([[2.0], [2.0], [-2.0], [-2.0]], forgetting=0.5)
    np.testing.assert_allclose(gamma[:, 0], [0.0, 0.0, 4.0, 2.0])


def test_cumulative_samples_equal_the_total_variation():
    # Independent of the recursion: Γ_k is the total variation of u_0, ..., u_k.
    u = np.random.default_rng(3).normal(size=(200, 3))
    expected = np.cumsum(np.abs(np.diff(u, axis=0, prepend=u[:1])), axis=0)
    np.testing.assert_allclose(chattering_of_samples(u), expected, rtol=1e-12)


@pytest.mark.parametrize(
    ("samples", "forgetting", "message"),
    [
        ([[1.0]], 1.5, r"^forgetting = 1\.5: must be in \[0, 1\]"),
        ([[1.0]], -0.1, r"^forgetting = -0\.1: must be in \[0, 1\]"),
        ([1.0, 2.0], 1.0, "samples must be 2-D"),
    ],
)
def test_bad_arguments_are_refused(samples, forgetting, message):
    with pytest.raises(ValueError, match=message):
        chattering_of_samples(samples, forgetting)
