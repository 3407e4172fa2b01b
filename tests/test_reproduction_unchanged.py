"""The reproduction's metrics and claim verdicts equal those recorded in
docs/reproduction/ (written by `contour reproduce --out docs/reproduction`), to 1e-9:
a refactor of the house must not move a number."""

import json
import math
from pathlib import Path

import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.claims import all_claims

DOCS = Path(__file__).resolve().parent.parent / "docs" / "reproduction"
# Measured on this machine, not the model: they differ from run to run.
NOT_THE_MODEL = {"wall_clock_time", "real_time_factor", "provenance", "complete", "files"}
PROVENANCE = {"controller"}  # which controller ran: the folder's, not compute_metrics'
ROW = {"row"}  # compute_metrics' numbers again, flat (diagrams.metrics.ROW)


@pytest.fixture(scope="module")
def runs():
    return {name: simulate(load_scenario(name)).logs for name in ("thesis_ch3", "thesis_ch4")}


def _leaves(value, path=""):
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _leaves(item, f"{path}.{key}" if path else key)
    elif isinstance(value, list):
        for i, item in enumerate(value):
            yield from _leaves(item, f"{path}[{i}]")
    else:
        yield path, value


@pytest.mark.parametrize("name", ["thesis_ch3", "thesis_ch4"])
def test_metrics_equal_the_recorded_ones(runs, name):
    recorded = json.loads((DOCS / name / "metrics.json").read_text())
    ours = compute_metrics(runs[name])
    assert recorded["controller"]["name"] == "hybrid"  # the scenario's, rebuildable
    for key in NOT_THE_MODEL | ROW | PROVENANCE | {"diverged", "interrupted", "simulated_time"}:
        recorded.pop(key, None)
    assert set(recorded) == set(ours)
    for (path, want), (_, got) in zip(_leaves(recorded), _leaves(ours), strict=True):
        if isinstance(want, float) and isinstance(got, float):
            assert math.isclose(got, want, rel_tol=1e-9, abs_tol=1e-12), path
        else:
            assert got == want, path


def test_claims_equal_the_recorded_ones(runs):
    recorded = json.loads((DOCS / "claims.json").read_text())
    ours = [c.__dict__ for c in all_claims(runs["thesis_ch3"], runs["thesis_ch4"])]
    assert ours == recorded
