"""The ablation command: one folder per variant and a comparison that matches them."""

import csv
import json

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.log_schema import read_log
from contour_tracking.diagrams.metrics import (
    compute_metrics,
    contact_events,
    first_contact_time,
    statistics_start,
)
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.ablation import (
    _overlay,
    _overlay_figure,
    load_plan,
    run_ablation,
)

PLAN = """
scenario: thesis_ch3
common: ["duration=1.0"]
variants:
  constant: []
  none: ["feedforward=!NoFeedforward {}"]
"""


@pytest.fixture(scope="module")
def ablation(tmp_path_factory):
    out = tmp_path_factory.mktemp("ablation")
    plan_file = out / "plan.yaml"
    plan_file.write_text(PLAN)
    plan = load_plan(plan_file)
    return plan, run_ablation(plan, out / "result", progress=False), out / "result"


def test_one_folder_per_variant_and_both_comparison_files(ablation):
    plan, rows, out = ablation
    assert [r["variant"] for r in rows] == ["constant", "none"]
    for name in plan.variants:
        assert (out / name / "log.npz").is_file() and (out / name / "metrics.json").is_file()
    for name in ("comparison.md", "comparison.csv", "force_error.png", "tangential_error.png"):
        assert (out / name).stat().st_size > 0


def test_comparison_csv_matches_each_variants_metrics_and_a_fresh_run(ablation):
    plan, _, out = ablation
    with open(out / "comparison.csv") as f:
        table = {row["variant"]: row for row in csv.DictReader(f)}
    for name, overrides in plan.variants.items():
        metrics = json.loads((out / name / "metrics.json").read_text())
        rms = metrics["normal_force_error"]["rms"]
        assert float(table[name]["force_error_rms [N]"]) == rms
        # The worker's run is the same deterministic simulation as one in this process.
        fresh = simulate(load_scenario(plan.scenario, plan.common + overrides))
        assert compute_metrics(fresh.logs)["normal_force_error"]["rms"] == rms


def test_plan_errors_name_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: thesis_ch3\nvariant: {a: []}\n")
    with pytest.raises(ScenarioError, match="variant: unknown key"):
        load_plan(bad)
    bad.write_text("scenario: thesis_ch3\nvariants: {a: [1, 2]}\n")
    with pytest.raises(ScenarioError, match=r"variants\.a\[0\]: expected str"):
        load_plan(bad)
    bad.write_text("scenario: thesis_ch3\n")
    with pytest.raises(ScenarioError, match="at least one variant"):
        load_plan(bad)


def _bouncing_logs(landing: float, bounces: int) -> dict:
    """2 s of logs: first contact at 0.1 s, `bounces` 20 ms contacts 30 ms apart, then
    contact for good from `landing` on; a tangential error falling from 1 cm."""
    t = 0.002 * np.arange(1000)
    touching = t >= landing
    for k in range(bounces):
        start = 0.1 + 0.03 * k
        touching |= (t >= start) & (t < start + 0.02)
    F_N = np.where(touching, 10.0 + 0.5 * np.sin(9 * t), 0.0)
    return {"t": t, "F_N": F_N, "F_ref": np.full(t.size, 10.0), "e_s": 0.01 * np.exp(-t)}


@pytest.mark.parametrize("error", ["force", "tangential"])
def test_overlay_starts_where_the_statistics_window_starts(error):
    logs = {"late": _bouncing_logs(0.5, 4), "early": _bouncing_logs(0.3, 2)}
    starts = {name: statistics_start(contact_events(g)) for name, g in logs.items()}
    assert starts == pytest.approx({"late": 0.7, "early": 0.5})  # bouncing over + 0.2 s
    # Not first contact + 0.5 s, the old start (0.6 s for both).
    assert all(first_contact_time(g) + 0.5 != pytest.approx(starts[n]) for n, g in logs.items())
    figure = _overlay_figure(logs, error)
    (ax,) = figure.axes
    assert ax.get_xlim()[0] == pytest.approx(min(starts.values()))
    for line in ax.get_lines()[:2]:
        name = line.get_label()
        assert line.get_xdata()[0] == pytest.approx(starts[name], abs=1e-9)
    assert "statistics window" in ax.get_title() and "0.2 s after" in ax.get_title()


def test_overlay_of_a_variant_that_never_settles_says_so(tmp_path):
    logs = {"settles": _bouncing_logs(0.3, 2), "bounces": _bouncing_logs(5.0, 20)}
    (ax,) = _overlay_figure(logs, "force").axes
    assert [line.get_label() for line in ax.get_lines()[:2]] == [
        "settles",
        "bounces (no statistics window)",
    ]
    assert ax.get_xlim()[0] == pytest.approx(0.5)
    _overlay(logs, "force", tmp_path / "force_error.svg", "svg")
    assert (tmp_path / "force_error.svg").read_bytes().startswith(b"<?xml")


def test_the_written_overlays_start_at_each_variants_window(ablation):
    plan, _, out = ablation
    logs = {name: read_log(out / name / "log.npz") for name in plan.variants}
    starts = [statistics_start(contact_events(g)) for g in logs.values()]
    (ax,) = _overlay_figure(logs, "tangential").axes
    assert ax.get_xlim()[0] == pytest.approx(min(starts))
