"""Names from user files that become folders under --out or labels are plain names
(diagrams/outputs.py plain_name): ablation variants, sweep variants, benchmark cases,
variations and controllers (issue 16, class 3)."""

import re

import pytest

from contour_tracking.diagrams.outputs import OutputError, plain_name
from contour_tracking.diagrams.scenario import ScenarioError
from contour_tracking.diagrams.studies import benchmark
from contour_tracking.diagrams.studies.ablation import AblationPlan, load_plan, run_ablation
from contour_tracking.diagrams.studies.sweep import SweepError, sweep_from_yaml

BAD = ["", "/etc", "a/b", "a\\b", "..", "../x", "a..b", "x\0y", ".hidden", "a b", "C:x"]
GOOD = ["fuzzy", "constant_1.5", "joints-contact", "hybrid_fuzzy_tuned", "v2", "_x", "1.0"]
SUFFIX = "is not a plain name (letters, digits, '.', '_', '-')"


@pytest.mark.parametrize("name", BAD)
def test_a_name_that_is_not_plain_is_refused_in_one_line(name):
    with pytest.raises(OutputError) as refused:
        plain_name(name, "plan.yaml: variants")
    assert str(refused.value) == f"plan.yaml: variants: {name!r} {SUFFIX}"
    assert "\n" not in str(refused.value)


@pytest.mark.parametrize("name", GOOD)
def test_a_plain_name_passes(name):
    assert plain_name(name, "here") == name


def test_the_error_is_the_callers():
    with pytest.raises(SweepError):
        plain_name("../x", "variants", SweepError)
    with pytest.raises(OutputError):
        plain_name(None, "variants")


def test_an_ablation_variant_must_be_a_plain_name(tmp_path):
    plan = tmp_path / "x.yaml"
    plan.write_text("scenario: thesis_ch3\nvariants:\n  '../x': []\n  ok: []\n")
    with pytest.raises(ScenarioError) as refused:
        load_plan(plan)
    assert str(refused.value) == f"{plan}: variants: '../x' {SUFFIX}"


def test_a_plan_made_in_code_is_checked_before_anything_runs(tmp_path):
    out = tmp_path / "out"
    with pytest.raises(ScenarioError, match=r"^variants: '/tmp/escaped' is not a plain name"):
        run_ablation(AblationPlan("thesis_ch3", [], {"/tmp/escaped": []}), out, progress=False)
    assert not out.exists()


def test_a_sweep_variant_must_be_a_plain_name():
    text = "scenario: thesis_ch4\nvariants: {'a/b': []}\ngrid: {duration: [1]}\n"
    with pytest.raises(SweepError) as refused:
        sweep_from_yaml(text, source="sweeps/x.yaml")
    assert str(refused.value) == f"sweeps/x.yaml: variants: 'a/b' {SUFFIX}"
    empty = "scenario: thesis_ch4\nvariants: {'': []}\ngrid: {duration: [1]}\n"
    with pytest.raises(SweepError, match=r"variants: '' is not a plain name"):
        sweep_from_yaml(empty, source="sweeps/x.yaml")


SUITE = """
cases:
  {case}: {{scenario: thesis_ch3}}
variations:
  {axis}: {{{option}: []}}
controllers: [{controller}]
controller_file: controllers.yaml
"""


@pytest.mark.parametrize(
    "field, names",
    [
        ("cases", {"case": "'../up'"}),
        ("variations", {"axis": "'.hidden'"}),
        ("variations.friction", {"option": "'a\\\\b'"}),
        ("controllers", {"controller": "'/abs'"}),
    ],
)
def test_benchmark_names_must_be_plain(tmp_path, field, names):
    given = {"case": "line", "axis": "friction", "option": "none", "controller": "mine"}
    given.update(names)
    (tmp_path / "controllers.yaml").write_text(
        f"controllers: {{mine: [], {given['controller']}: []}}\n"
    )
    suite = tmp_path / "suite.yaml"
    suite.write_text(SUITE.format(**given))
    with pytest.raises(benchmark.BenchmarkError) as refused:
        benchmark.load_suite(suite)
    message = str(refused.value)
    assert message.startswith(f"{suite}: {field}: ") and message.endswith(SUFFIX)
    assert "\n" not in message


def test_two_benchmark_cases_in_one_folder_are_refused(tmp_path):
    (tmp_path / "controllers.yaml").write_text("controllers: {mine: []}\n")
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "cases:\n  a-b: {scenario: thesis_ch3}\n  a: {scenario: thesis_ch3}\n"
        "variations:\n  v: {b-c: [], c: []}\n"
        "controllers: [mine]\ncontroller_file: controllers.yaml\n"
    )
    with pytest.raises(benchmark.BenchmarkError, match=r"both the folder runs/a-b-c;"):
        benchmark.load_suite(suite)


def test_the_repositorys_own_files_pass():
    from pathlib import Path

    from contour_tracking.diagrams.studies.sweep import load_sweep

    root = Path(__file__).resolve().parents[1]
    for plan in (root / "ablations").glob("*.yaml"):
        load_plan(plan)
    for suite in (root / "benchmarks" / "suites").glob("*.yaml"):
        benchmark.load_suite(suite)
    for sweep in (root / "sweeps").glob("*.yaml"):
        load_sweep(sweep, check=False)


CASE = "differ only in case (one folder on a case-insensitive filesystem"
CASE_PATTERN = re.escape(CASE)


def test_names_that_differ_only_in_case_are_refused_naming_both():
    seen: dict[str, str] = {}
    assert plain_name("Stiff", "plan.yaml: variants", seen=seen) == "Stiff"
    plain_name("soft", "plan.yaml: variants", seen=seen)
    with pytest.raises(OutputError) as refused:
        plain_name("stiff", "plan.yaml: variants", seen=seen)
    assert str(refused.value) == (
        f"plan.yaml: variants: 'Stiff' and 'stiff' {CASE}, as macOS's and Windows' are); "
        "rename one"
    )
    plain_name("stiff", "plan.yaml: variants")  # alone, without the others, it is plain


def test_ablation_and_sweep_variants_that_differ_only_in_case_are_refused(tmp_path):
    plan = tmp_path / "x.yaml"
    plan.write_text("scenario: thesis_ch3\nvariants:\n  Stiff: ['wall.k_wall=2e5']\n  stiff: []\n")
    with pytest.raises(
        ScenarioError, match=rf"^{plan}: variants: 'Stiff' and 'stiff' {CASE_PATTERN}"
    ):
        load_plan(plan)
    with pytest.raises(ScenarioError, match=rf"^variants: 'A' and 'a' {CASE_PATTERN}"):
        run_ablation(AblationPlan("thesis_ch3", [], {"A": [], "a": []}), tmp_path / "out")
    assert not (tmp_path / "out").exists()
    text = "scenario: thesis_ch4\nvariants: {Fuzzy: [], fuzzy: []}\ngrid: {duration: [1]}\n"
    with pytest.raises(
        SweepError, match=rf"^sweeps/x.yaml: variants: 'Fuzzy' and 'fuzzy' {CASE_PATTERN}"
    ):
        sweep_from_yaml(text, source="sweeps/x.yaml")


@pytest.mark.parametrize(
    "field, names, twins",
    [
        ("cases", {"case": "Line", "case2": "line"}, "'Line' and 'line'"),
        ("variations.friction", {"option": "None", "option2": "none"}, "'None' and 'none'"),
        ("controllers", {"controller": "Mine", "controller2": "mine"}, "'Mine' and 'mine'"),
    ],
)
def test_benchmark_names_that_differ_only_in_case_are_refused(tmp_path, field, names, twins):
    given = {"case": "line", "case2": "disc", "option": "none", "option2": "sine"}
    given.update({"controller": "mine", "controller2": "yours", **names})
    (tmp_path / "controllers.yaml").write_text(
        f"controllers: {{{given['controller']}: [], {given['controller2']}: []}}\n"
    )
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        f"cases:\n  {given['case']}: {{scenario: thesis_ch3}}\n"
        f"  {given['case2']}: {{scenario: thesis_ch3}}\n"
        f"variations:\n  friction: {{{given['option']}: [], {given['option2']}: []}}\n"
        f"controllers: [{given['controller']}, {given['controller2']}]\n"
        "controller_file: controllers.yaml\n"
    )
    with pytest.raises(benchmark.BenchmarkError) as refused:
        benchmark.load_suite(suite)
    assert str(refused.value).startswith(f"{suite}: {field}: {twins} {CASE}")


def test_two_benchmark_cases_whose_folders_differ_only_in_case_are_refused(tmp_path):
    (tmp_path / "controllers.yaml").write_text("controllers: {mine: []}\n")
    suite = tmp_path / "suite.yaml"
    suite.write_text(
        "cases:\n  a-B: {scenario: thesis_ch3}\n  a: {scenario: thesis_ch3}\n"
        "variations:\n  v: {x: [], b-x: []}\n"  # a-B with x, a with b-x
        "controllers: [mine]\ncontroller_file: controllers.yaml\n"
    )
    with pytest.raises(benchmark.BenchmarkError) as refused:
        benchmark.load_suite(suite)
    assert "are runs/a-B-x and runs/a-b-x, one folder on a case-insensitive filesystem" in str(
        refused.value
    )


# A variant's folder may not be a path the study writes in OUT itself.

OWN = ["scenarios", "results.csv", "provenance.json", "comparison.md", "force_error.svg"]


def test_a_name_the_study_writes_itself_is_refused_case_aside():
    taken = {"scenarios": "each base scenario with every field"}
    for name in ("scenarios", "Scenarios"):
        with pytest.raises(OutputError) as refused:
            plain_name(name, "plan.yaml: variants", taken=taken)
        assert str(refused.value) == (
            f"plan.yaml: variants: {name!r} would share a path with the study's own "
            "scenarios in its output folder (each base scenario with every field); rename it"
        )
    assert plain_name("scenarios_2", "plan.yaml: variants", taken=taken) == "scenarios_2"


@pytest.mark.parametrize("name", [*OWN, "Results.CSV"])
def test_an_ablation_variant_named_as_the_studys_own_output_is_refused(tmp_path, name):
    from contour_tracking.diagrams.studies.ablation import TAKEN

    plan = tmp_path / "x.yaml"
    plan.write_text(f"scenario: thesis_ch3\nvariants:\n  ok: []\n  {name}: []\n")
    with pytest.raises(ScenarioError) as refused:
        load_plan(plan)
    own = next(n for n in TAKEN if n.casefold() == name.casefold())
    assert str(refused.value) == (
        f"{plan}: variants: {name!r} would share a path with the study's own {own} in its "
        f"output folder ({TAKEN[own]}); rename it"
    )
    out = tmp_path / "out"
    with pytest.raises(ScenarioError, match=rf"^variants: '{re.escape(name)}' would share"):
        run_ablation(AblationPlan("thesis_ch3", [], {name: []}), out, progress=False)
    assert not out.exists()


@pytest.mark.parametrize("fmt", ["png", "pdf"])
def test_what_an_ablation_writes_beside_its_variants_is_all_taken(tmp_path, fmt):
    from contour_tracking.diagrams.studies.ablation import TAKEN

    plan = AblationPlan("thesis_ch3", ["duration=0.3"], {"a": [], "b": ["duration=0.4"]})
    out = tmp_path / "out"
    run_ablation(plan, out, fmt, workers=1, progress=False)
    # Hidden names (its lock) cannot be variants' anyway: plain names do not start with '.'.
    own = {p.name for p in out.iterdir() if p.name not in plan.variants}
    assert {n for n in own if not n.startswith(".")} <= set(TAKEN), own - set(TAKEN)
