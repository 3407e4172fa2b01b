"""A results-table row whose swept value was edited (`abc`) is dropped with a warning
and rerun, as the other hand edits are (issue 23, class 6)."""

from contour_tracking.diagrams.cli import main
from contour_tracking.diagrams.studies.results_table import RESULTS, read_results


def test_a_swept_value_edited_to_text_is_dropped_with_a_warning_and_rerun(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text("scenario: thesis_ch3\ngrid: {duration: [0.01, 0.02]}\n")
    argv = ["sweep", str(sweep), "--workers", "1", "--out", str(tmp_path / "out")]
    assert main(argv) == 0
    table = tmp_path / "out" / RESULTS
    lines = table.read_text().splitlines()
    run_id = lines[1].split(",")[0]
    lines[1] = lines[1].replace(",default,0.01,", ",default,abc,")
    table.write_text("\n".join(lines) + "\n")
    capsys.readouterr()
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert (
        f"warning: {table}: run {run_id} dropped (its duration is 'abc', its run's '0.01')" in err
    )
    rows = read_results(table)[1]
    assert sorted(r["duration"] for r in rows) == ["0.01", "0.02"]
