"""The benchmark's statistics (diagrams/studies/ranking.py): the bootstrap interval, the
tie rule and the Pareto set, on numbers made by hand."""

import math

import numpy as np
import pytest

from contour_tracking.diagrams.studies.ranking import (
    FAILED,
    Estimate,
    estimate,
    pareto_set,
    rank_text,
    tied_ranks,
)


def test_the_bootstrap_interval_covers_a_known_mean_about_95_percent_of_the_time():
    # Samples of 20 from N(3, 1): the interval of the mean holds 3 in about 95 % of them
    # (the percentile interval is a little narrow for n = 20: 91-96 % is expected).
    rng = np.random.default_rng(7)
    held = 0
    for _ in range(200):
        e = estimate(list(rng.normal(3.0, 1.0, 20)))
        assert e.low < e.mean < e.high
        held += e.low <= 3.0 <= e.high
    assert 0.89 <= held / 200 <= 0.98
    # Its width is about 2 · 1.96 · σ/√n.
    wide = estimate(list(rng.normal(3.0, 1.0, 400)))
    assert wide.high - wide.low == pytest.approx(2 * 1.96 / 20, rel=0.15)


def test_an_interval_is_seeded_and_a_constant_sample_has_none():
    values = [0.2, 0.25, 0.21, 0.3, 0.22]
    assert estimate(values) == estimate(values)
    assert estimate([1.5]) == Estimate(1.5, 1.5, 1.5)
    assert estimate([4, 4, 4]) == Estimate(4.0, 4.0, 4.0)
    assert estimate([1.0, None, 2.0]) is FAILED and estimate([]) is FAILED


def test_overlapping_intervals_share_a_rank_and_the_next_takes_its_place():
    ranks = tied_ranks(
        {
            "a": Estimate(1.0, 0.8, 1.2),
            "b": Estimate(1.1, 1.15, 1.3),  # overlaps a: tied with it
            "c": Estimate(1.5, 1.25, 1.6),  # overlaps b but not the group's leader a
            "d": Estimate(3.0, 3.0, 3.0),
            "e": FAILED,
            "f": FAILED,
        }
    )
    assert ranks == {
        "a": (1, True),
        "b": (1, True),
        "c": (3, False),
        "d": (4, False),
        "e": (5, True),
        "f": (5, True),
    }
    assert rank_text(*ranks["a"]) == "1=" and rank_text(*ranks["c"]) == "3"


def test_the_pareto_set_is_who_no_other_beats_on_every_metric():
    rows = {
        "fast": (0.2, 5.0, 3.0),
        "smooth": (1.0, 1.0, 1.0),
        "worse_than_smooth": (1.0, 1.0, 2.0),  # equal on two, worse on one: dominated
        "twin": (1.0, 1.0, 1.0),  # equal to smooth on all: neither beats the other
        "failed": (math.inf, math.inf, math.inf),
        "middle": (0.5, 3.0, 2.0),
    }
    assert pareto_set(rows) == ["fast", "smooth", "twin", "middle"]
