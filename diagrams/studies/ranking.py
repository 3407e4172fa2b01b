"""The benchmark's metrics and statistics: what a case ranks by (METRICS; a run's value
of each, None for a failed run's, or an unsettled run's steady ones), a mean and its
95 % bootstrap interval over seeds, ranks in which overlapping intervals tie, and the
Pareto set of a case.

The interval is scipy.stats.bootstrap's percentile interval (9999 resamples, seeded, so
a rerun is bit-identical): with 5 seeds BCa's jackknife acceleration is too noisy to
trust, and the percentile interval makes no assumption on the distribution. A sample
whose values are all equal (a noiseless case's one run, or a count that does not move)
has the zero-width interval [v, v].
"""

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

SETTLED = "settled"  # whether the run had settled when its case's steady window opened
FORCE_ERROR = "force_error_rms [N]"
TANGENTIAL_ERROR = "tangential_error_rms [m]"
CHATTERING = "torque_chattering [N·m]"


@dataclass(frozen=True)
class Metric:
    column: str  # the row's name; "settling" is bouncing_end − first_contact
    heading: str
    steady: bool  # over the case's steady window (else from first contact)


# The metrics each case ranks by (lower is better), by the names a suite's `ranking` uses.
METRICS = {
    "force_rms": Metric(FORCE_ERROR, "F error RMS [N]", True),
    "e_s_rms": Metric(TANGENTIAL_ERROR, "e_s RMS [m]", True),
    "impact_peak": Metric("impact_peak [N]", "impact peak [N]", False),
    "settling_time": Metric("settling", "settling [s]", False),
    "lift_offs": Metric("lift_offs", "lift-offs", False),
    "chattering": Metric(CHATTERING, "Γ_τ [N·m]", True),
    "effort": Metric("torque_effort [N²·m²·s]", "Σ τ²Δt [N²·m²·s]", True),
}


def metric_value(row: dict, metric: Metric):
    """A run's value of a metric, None when it counts as failed: a failed or diverged
    run; a steady metric of a run not settled when its window opened."""
    if row["status"] in ("failed", "diverged", "never_touched"):
        return None
    if metric.steady and not row.get(SETTLED):
        return None
    if metric.column == "settling":
        end, first = row.get("bouncing_end [s]"), row.get("first_contact [s]")
        return None if end is None or first is None else end - first
    return row.get(metric.column)


CONFIDENCE = 0.95
RESAMPLES = 9999
BOOTSTRAP_SEED = 0


@dataclass(frozen=True)
class Estimate:
    mean: float  # math.inf: failed (a run that is not judged counts as the worst)
    low: float
    high: float

    @property
    def failed(self) -> bool:
        return math.isinf(self.mean)


FAILED = Estimate(math.inf, math.inf, math.inf)


def estimate(values) -> Estimate:
    """The mean of `values` and its CONFIDENCE bootstrap interval; FAILED if any value
    is None (a run without that metric fails the metric for every seed)."""
    if not len(values) or any(v is None for v in values):
        return FAILED
    sample = np.asarray(values, dtype=float)
    mean = float(sample.mean())
    if np.all(sample == sample[0]):
        return Estimate(mean, mean, mean)
    interval = stats.bootstrap(
        (sample,),
        np.mean,
        confidence_level=CONFIDENCE,
        n_resamples=RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(BOOTSTRAP_SEED),
    ).confidence_interval
    return Estimate(mean, float(interval.low), float(interval.high))


def tied_ranks(estimates: dict[str, Estimate]) -> dict[str, tuple[int, bool]]:
    """name → (rank, tied), lower is better. Sorted by mean (then name); each one joins
    the group of the one before it when its interval overlaps that group's leader's
    (the first of the group, the best mean), and takes the leader's rank; a new group
    takes its place in the order (competition ranking: 1, 1, 3). Failed ones share the
    rank after every other. `tied`: the rank is shared."""
    order = sorted(estimates, key=lambda n: (estimates[n].mean, n))
    ranks: dict[str, int] = {}
    leader = None
    for place, name in enumerate(order, start=1):
        mine = estimates[name]
        if leader is not None and (
            (mine.failed and estimates[leader].failed)
            or (not mine.failed and mine.low <= estimates[leader].high)
        ):
            ranks[name] = ranks[leader]
        else:
            leader, ranks[name] = name, place
    shared = [ranks[n] for n in order]
    return {n: (ranks[n], shared.count(ranks[n]) > 1) for n in order}


def rank_text(rank: int, tied: bool) -> str:
    """A rank as the tables write it: "2=" when shared."""
    return f"{rank}=" if tied else str(rank)


def pareto_set(points: dict[str, tuple[float, ...]]) -> list[str]:
    """The names no other beats on every coordinate (lower is better): not dominated,
    i.e. no other is ≤ on all and < on one. In the given order."""

    def dominates(a, b):
        return all(x <= y for x, y in zip(a, b, strict=True)) and any(
            x < y for x, y in zip(a, b, strict=True)
        )

    return [
        name
        for name, mine in points.items()
        if not any(dominates(other, mine) for o, other in points.items() if o != name)
    ]
