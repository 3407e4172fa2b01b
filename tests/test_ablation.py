"""The ablation command: one folder per variant and a comparison that matches them."""

import csv
import json

import pytest

from diagrams.build import simulate
from diagrams.metrics import compute_metrics
from diagrams.scenario import ScenarioError, load_scenario
from diagrams.studies.ablation import load_plan, run_ablation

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
