"""`contour reproduce` end to end, into a temporary folder: what it writes, checked
against the logs it wrote, and that it reads nothing under docs/."""

import json
import os
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario, scenario_to_yaml
from contour_tracking.diagrams.studies import reproduce
from contour_tracking.diagrams.studies.claims import WINDOW_RULES, all_claims

ROOT = Path(__file__).resolve().parents[1]
RUNS = {
    "thesis_ch3": ("thesis_ch3", []),
    "thesis_ch4": ("thesis_ch4", []),
    "thesis_ch4_velocity_error": ("thesis_ch4", ["feedforward.velocity_gain_error=velocity"]),
}


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    """(output folder, every path opened while `reproduce` ran)."""
    out = tmp_path_factory.mktemp("reproduce")
    opened, recording = [], [True]

    def record(event, args):
        # The audit hook cannot be removed: it stops recording once the run is over.
        if recording[0] and event == "open" and isinstance(args[0], str | bytes | os.PathLike):
            opened.append(os.path.abspath(os.fsdecode(args[0])))

    sys.addaudithook(record)
    try:
        assert reproduce.main(str(out)) == 0
    finally:
        recording[0] = False
    return out, [Path(p) for p in opened]


@pytest.fixture(scope="module")
def out(reproduced):
    return reproduced[0]


@pytest.fixture(scope="module")
def logs(out):
    return {name: dict(np.load(out / name / "log.npz")) for name in RUNS}


@pytest.fixture(scope="module")
def report(out):
    return (out / "report.md").read_text()


def section(text: str, heading: str) -> str:
    """The text under `heading` up to the next heading of any level."""
    body = text.split(f"\n{heading}\n", 1)[1]
    return re.split(r"\n#+ ", body, maxsplit=1)[0]


def table_rows(text: str) -> list[list[str]]:
    """The body rows of the markdown table(s) in `text`, as stripped cells."""
    rows = [line for line in text.splitlines() if line.startswith("| ")]
    return [[c.strip() for c in line.strip("|").split("|")] for line in rows[1:]]


def verdict(claim) -> str:
    return "yes" if claim.holds else "**no**"


def test_nothing_under_docs_is_read(reproduced):
    _, opened = reproduced
    assert opened, "the audit hook saw no file opened at all"
    docs = ROOT / "docs"
    assert [p for p in opened if p.is_relative_to(docs)] == []


@pytest.mark.parametrize("name", sorted(RUNS))
def test_each_run_folder_holds_its_log_metrics_and_scenario(out, logs, name):
    folder = out / name
    assert {"log.npz", "metrics.json", "scenario.yaml"} <= {p.name for p in folder.iterdir()}
    recorded = json.loads((folder / "metrics.json").read_text())
    # The metrics are those of the log beside them (through JSON, as written).
    ours = json.loads(json.dumps(compute_metrics(logs[name])))
    assert {k: recorded[k] for k in ours} == ours
    assert recorded["complete"] and recorded["diverged"] is None
    # The scenario file reruns the scenario that was run, every field filled in.
    scenario, overrides = RUNS[name]
    rerun = load_scenario(str(folder / "scenario.yaml"))
    assert scenario_to_yaml(rerun) == scenario_to_yaml(load_scenario(scenario, overrides))


def test_the_velocity_error_run_tunes_k_V_from_the_velocity_error(out):
    position = load_scenario(str(out / "thesis_ch4" / "scenario.yaml"))
    velocity = load_scenario(str(out / "thesis_ch4_velocity_error" / "scenario.yaml"))
    assert position.feedforward.velocity_gain_error == "position"
    assert velocity.feedforward.velocity_gain_error == "velocity"


def test_claims_json_holds_the_claims_of_the_logs_written(out, logs):
    recorded = json.loads((out / "claims.json").read_text())
    ours = all_claims(logs["thesis_ch3"], logs["thesis_ch4"])
    assert recorded == [c.__dict__ for c in ours]
    assert len(recorded) == 9


def test_the_report_tables_the_nine_claims_and_counts_those_that_hold(report, logs):
    claims = all_claims(logs["thesis_ch3"], logs["thesis_ch4"])
    body = section(report, "## The thesis's numbers beside ours")
    assert f"{sum(c.holds for c in claims)} of 9 claims hold." in body
    rows = table_rows(body)
    assert rows == [
        [str(c.chapter), c.claim, c.thesis, c.ours, c.criterion, verdict(c)] for c in claims
    ]


def test_the_window_table_judges_every_claim_under_every_window_rule(report, logs):
    body = section(report, "### With the statistics window starting elsewhere")
    header = next(line for line in body.splitlines() if line.startswith("| ch."))
    assert [c.strip() for c in header.strip("|").split("|")][2:] == [
        f"from {label}" for label, _ in WINDOW_RULES
    ]
    rows = table_rows(body)
    assert len(rows) == 9
    for column, (_, rule) in enumerate(WINDOW_RULES, start=2):
        claims = all_claims(logs["thesis_ch3"], logs["thesis_ch4"], rule)
        assert [r[column] for r in rows] == [f"{verdict(c)}: {c.ours}" for c in claims]
    # The first column is the headline table's verdicts.
    headline = table_rows(section(report, "## The thesis's numbers beside ours"))
    assert [r[2].split(":")[0] for r in rows] == [h[-1] for h in headline]


def test_the_assumed_values_are_those_of_the_scenario_run(report, out):
    s = load_scenario(str(out / "thesis_ch3" / "scenario.yaml"))
    f, tip = s.friction, s.start.tip
    body = section(report, "## Assumed values of the unknowns")
    assert f"{f.Fc1:g}, {f.Fc2:g} N·m" in body
    assert f"({tip[0]:g}, {tip[1]:g}) m, elbow sign {s.start.elbow_sign:+d}" in body
    assert f"low-pass at {s.controller.derivative.cutoff:g} Hz" in body


def test_every_study_the_report_names_exists(report):
    named = set(re.findall(r"\b(?:docs|tests)/[\w./-]+\.(?:md|py)\b", report))
    assert {"docs/calibration.md", "docs/claim_robustness.md"} <= named
    assert [p for p in sorted(named) if not (ROOT / p).is_file()] == []


def test_every_figure_listed_exists_and_every_thesis_figure_is_there(report, out):
    listed = re.findall(r"^- \[([^\]]+)\]\(figures/\1\)$", report, flags=re.M)
    assert sorted(listed) == sorted(p.name for p in (out / "figures").iterdir())
    for name in listed:
        assert (out / "figures" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    numbers = {name.split("_")[1] for name in listed}
    thesis = {f"3.2.{i}" for i in range(1, 6)} | {f"4.{i}" for i in range(1, 11)}
    assert thesis <= numbers, thesis - numbers


def test_a_claim_study_given_explicitly_puts_its_shares_in_the_report(logs):
    # Two settings, by hand: claims 0, 2 and 3 hold in one each, claim 1 in both, the
    # rest in none; claim 3 never holds together with claim 0 or 2.
    claims = all_claims(logs["thesis_ch3"], logs["thesis_ch4"])
    label = WINDOW_RULES[0][0]
    first = [True, True, True, False] + [False] * 5
    second = [False, True, False, True] + [False] * 5
    record = {
        "claims": [c.claim for c in claims],
        "results": [{"verdicts": {label: first}}, {"verdicts": {label: second}}],
    }
    text = reproduce._robustness_section(claims, record)
    shares = [row[-1] for row in table_rows(text)]
    assert shares == ["50%", "100%", "50%", "50%"] + ["0%"] * 5
    assert "At most 3 of the 9 claims hold in any one setting" in text
    assert f"“{claims[0].claim}” with “{claims[3].claim}”" in text
    assert f"“{claims[2].claim}” with “{claims[3].claim}”" in text
    with pytest.raises(ValueError, match="other claims"):
        reproduce._robustness_section(claims[:8], record)
