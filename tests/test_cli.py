"""The `contour` command line: help with defaults, one-line errors, --out, progress."""

import io
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams import cli
from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.cli import SimulationProgress, main
from contour_tracking.diagrams.log_schema import read_log, write_log
from contour_tracking.diagrams.outputs import EXIT_BAD_INPUT
from contour_tracking.diagrams.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SHORT = ["--set", "duration=0.5", "--no-figures"]


def one_error_line(err: str) -> str:
    """The single `error: ...` line of stderr, after checking it is one."""
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


# --help: every option's default.


def help_of(capsys, *argv) -> str:
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    return capsys.readouterr().out


def option_entries(help_text: str) -> dict[str, str]:
    """Each option's entry in --help: its flags and help, lines joined."""
    entries, current = {}, None
    for line in help_text.splitlines():
        if line.startswith("  -"):
            current = line.split()[0].rstrip(",")
            entries[current] = line.strip()
        elif line.startswith("   ") and current is not None:
            entries[current] += " " + line.strip()
        else:
            current = None
    return {flag: " ".join(text.split()) for flag, text in entries.items()}


def test_run_help_shows_each_options_default(capsys):
    entries = option_entries(help_of(capsys, "run"))
    assert "(default: out/<scenario>)" in entries["--out"]
    assert "(default: off)" in entries["--no-figures"]
    assert "(default: off)" in entries["--overwrite"]
    assert "(default: none, the scenario as it is)" in entries["--set"]
    assert "N/m" in entries["--set"]  # a value's unit is the field's


def test_every_commands_options_show_their_default(capsys):
    commands = re.search(r"\{([a-z,-]+)\}", help_of(capsys)).group(1).split(",")
    assert {"run", "export", "figures", "sweep", "catalogue-errors"} <= set(commands)
    for command in commands:
        entries = option_entries(help_of(capsys, command))
        entries.pop("-h")
        for flag, text in entries.items():
            assert "(default: " in text, f"contour {command} {flag}: {text}"
    study = option_entries(help_of(capsys, "sweep"))
    assert "(default: 2)" in study["--workers"]  # argparse's, from the default itself


# A missing input file: one line naming it, exit 2.


@pytest.mark.parametrize("command", ["figures", "export"])
def test_a_folder_without_a_log_is_one_line_naming_the_file(tmp_path, capsys, command):
    assert main([command, str(tmp_path)]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err)
    assert line == f"error: {tmp_path}: not a run folder (no metrics.json, no log.npz)"


def test_figures_without_the_scenario_names_it(tmp_path, capsys):
    logs = simulate(load_scenario("thesis_ch3", ["duration=0.5"])).logs
    write_log(tmp_path / "log.npz", logs)
    assert main(["figures", str(tmp_path)]) == EXIT_BAD_INPUT
    assert str(tmp_path / "scenario.yaml") in one_error_line(capsys.readouterr().err)


# Output into a closed pipe (`contour ... | head`): no traceback.


def test_a_closed_stdout_is_no_traceback(tmp_path):
    write_log(tmp_path / "log.npz", simulate(load_scenario("thesis_ch3", ["duration=0.5"])).logs)
    read_end, write_end = os.pipe()
    os.close(read_end)  # as `head` does once it has its lines: every write fails (EPIPE)
    try:
        done = subprocess.run(
            [sys.executable, "-m", "contour_tracking.diagrams.cli", "export", str(tmp_path)],
            stdout=write_end,
            stderr=subprocess.PIPE,
            text=True,
            cwd=ROOT,
            timeout=120,
        )
    finally:
        os.close(write_end)
    assert "Traceback" not in done.stderr and "Exception ignored" not in done.stderr
    assert done.stderr == ""
    assert done.returncode == cli.EXIT_BROKEN_PIPE == 1
    assert (tmp_path / "log.csv").is_file()  # the work was done; only its report was lost


def test_help_into_head_is_no_traceback():
    done = subprocess.run(
        f"{sys.executable} -m contour_tracking.diagrams.cli catalogue-errors --help | head -1",
        shell=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert done.stdout.startswith("usage: contour catalogue-errors")
    assert "Traceback" not in done.stderr


# --set with a value that is not YAML: the user's words, not the YAML built from them.


@pytest.mark.parametrize(
    "override, expected",
    [
        (
            "feedforward=!Constant",
            "error: override 'feedforward=!Constant': value '!Constant' is not valid YAML "
            "for feedforward (the tag !Constant must be followed by a mapping of its fields, "
            "e.g. !Constant {})",
        ),
        (
            "wall.k_wall=[1",
            "error: override 'wall.k_wall=[1': value '[1' is not valid YAML for wall.k_wall "
            "(expected ',' or ']', but got the end of the value at column 3)",
        ),
        (
            "feedforward=!ConstantGains {k_V: !Big 3}",
            "error: override 'feedforward=!ConstantGains {k_V: !Big 3}': value "
            "'!ConstantGains {k_V: !Big 3}' is not valid YAML for feedforward (the tag !Big "
            "at column 22 must be followed by a mapping of its fields, e.g. !Big {})",
        ),
    ],
)
def test_an_overrides_bad_yaml_quotes_the_value_and_names_the_key(
    tmp_path, capsys, override, expected
):
    out = tmp_path / "out"
    assert main(["run", "thesis_ch3", "--set", override, "--out", str(out)]) == EXIT_BAD_INPUT
    assert one_error_line(capsys.readouterr().err) == expected
    assert not out.exists()  # refused before anything was made


def test_good_overrides_still_run(tmp_path, capsys):
    good = ["feedforward=!ConstantGains {k_V: 1}", "controller.torque_limits=[200, 40]"]
    argv = ["run", "thesis_ch3", *SHORT, "--out", str(tmp_path)]
    assert main([*argv, *(f"--set={o}" for o in good)]) == 0
    assert "k_V: 1.0" in (tmp_path / "scenario.yaml").read_text()


# --out: a previous run's files are not left beside a new one.


def test_a_non_empty_out_is_refused_before_simulating(tmp_path, capsys, monkeypatch):
    (tmp_path / "log.npz").write_text("the previous run's")
    (tmp_path / "fig_3.2.2_normal_force.png").write_text("the previous run's")
    monkeypatch.setattr(cli, "simulate", lambda *a, **k: pytest.fail("simulated"))
    assert main(["run", "thesis_ch3", *SHORT, "--out", str(tmp_path)]) == EXIT_BAD_INPUT
    line = one_error_line(capsys.readouterr().err)
    assert line.startswith(f"error: --out {tmp_path}: not empty (fig_3.2.2_normal_force.png")
    assert "--overwrite" in line
    assert (tmp_path / "log.npz").read_text() == "the previous run's"


def test_an_out_that_is_a_file_is_refused_before_simulating(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(cli, "simulate", lambda *a, **k: pytest.fail("simulated"))
    path = tmp_path / "a_file"
    path.write_text("")
    for out in (path, path / "run"):
        assert main(["run", "thesis_ch3", *SHORT, "--out", str(out)]) == EXIT_BAD_INPUT
        assert f"error: --out {out}: " in one_error_line(capsys.readouterr().err)


def test_overwrite_replaces_the_previous_runs_files_and_keeps_the_rest(tmp_path, capsys):
    stale = ["fig_3.2.1_path.png", "replay.html", "log.csv", "diagram.svg", ".log.npz.x1.npz"]
    for name in [*stale, "log.npz", "notes.txt"]:
        (tmp_path / name).write_text("old")
    assert main(["run", "thesis_ch3", *SHORT, "--overwrite", "--out", str(tmp_path)]) == 0
    left = [n for n in stale if (tmp_path / n).is_file() and (tmp_path / n).read_text() == "old"]
    assert not left  # removed, or written anew (diagram.svg, where Graphviz is installed)
    assert read_log(tmp_path / "log.npz")["t"][-1] == pytest.approx(0.5)
    assert (tmp_path / "notes.txt").read_text() == "old"  # not a run's: not ours to remove
    assert "0.5 s simulated (" in capsys.readouterr().out  # and the real-time factor


# Progress: one updating line on stderr, for a long run or on a terminal.


class Terminal(io.StringIO):
    def isatty(self):
        return True


def test_progress_on_a_terminal_is_one_line_redrawn():
    terminal = Terminal()
    bar = SimulationProgress(2.0, stream=terminal)
    bar(0.5)
    bar(1.0)
    bar.close()
    text = terminal.getvalue()
    assert "\n" not in text[:-1] and text.endswith("\n") and text.count("\r") == 3
    assert "] 1.0/2.0 s simulated, " in text and "x real time, " in text and "ETA " in text
    assert "[" + "#" * 12 + "." * 12 + "]" in text


def test_progress_elsewhere_waits_for_a_long_run():
    stream = io.StringIO()
    bar = SimulationProgress(2.0, stream=stream, delay=3600)
    bar(1.0)
    assert stream.getvalue() == ""
    bar.delay = 0  # as if an hour had passed
    bar(1.5)
    bar.close()
    assert stream.getvalue().startswith("[##################......] 1.5/2.0 s simulated")
    assert stream.getvalue().count("\n") == 1


def test_a_run_shows_its_progress_once_it_takes_long(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    assert main(["run", "thesis_ch3", *SHORT, "--out", str(out)]) == 0
    assert capsys.readouterr().err == ""  # a short run, not on a terminal: nothing
    monkeypatch.setattr(cli, "PROGRESS_DELAY", 0.0)  # every run is long
    args = ["run", "thesis_ch3", "--set", "duration=1", "--no-figures", "--out", str(out)]
    assert main([*args, "--overwrite"]) == 0
    err = capsys.readouterr().err
    assert "] 0.5/1.0 s simulated, " in err and "] 1.0/1.0 s simulated, " in err
    assert np.isclose(read_log(out / "log.npz")["t"][-1], 1.0)


def test_a_run_writes_its_replay_and_the_figures_that_fit_it(tmp_path, capsys):
    out = tmp_path / "fuzzy"
    assert (
        main(["run", "thesis_ch4", "--set", "duration=1", "--format", "svg", "--out", str(out)])
        == 0
    )
    names = {p.name for p in out.iterdir()}
    assert "replay.html" in names and "fig_4.8_gains.svg" in names  # a fuzzy run's gains
    assert not any(n.startswith("fig_3.2.") for n in names)  # not chapter 3's set
    (out / "replay.html").unlink()
    assert main(["replay", str(out)]) == 0
    assert (out / "replay.html").stat().st_size > 100_000


@pytest.mark.parametrize(
    "command",
    [
        ["sweep", str(ROOT / "sweeps" / "fuzzy_advantage.yaml")],
        ["reproduce"],
        ["benchmark", str(ROOT / "benchmarks" / "suites" / "default.yaml")],
    ],
    ids=lambda c: c[0],
)
def test_a_studys_out_under_a_file_is_refused_before_any_work(tmp_path, capsys, command):
    taken = tmp_path / "a_file"
    taken.write_text("not a folder")
    for out, problem in ((taken, "is a file, not a folder"), (taken / "sub", "is a file")):
        start = time.perf_counter()
        assert main([*command, "--out", str(out)]) == EXIT_BAD_INPUT
        assert time.perf_counter() - start < 2.0  # refused before simulating anything
        assert problem in one_error_line(capsys.readouterr().err)


def test_an_interrupted_reproduce_does_not_claim_logs_it_did_not_write(
    tmp_path, capsys, monkeypatch
):
    from contour_tracking.diagrams.build import SimulationInterrupted
    from contour_tracking.diagrams.studies import reproduce

    partial = simulate(load_scenario("thesis_ch3", ["duration=0.2"]))

    def interrupted(*args, **kwargs):
        raise SimulationInterrupted(partial)

    monkeypatch.setattr(reproduce, "simulate_scenarios", interrupted)
    assert main(["reproduce", "--workers", "1", "--out", str(tmp_path / "r")]) == 130
    err = capsys.readouterr().err
    assert "interrupted: written: nothing;" in err and "logs up to then are written" not in err


def test_ctrl_c_while_the_figures_are_drawn_keeps_the_run_and_says_so(
    tmp_path, capsys, monkeypatch
):
    from contour_tracking.diagrams.outputs import verify_run_folder
    from contour_tracking.diagrams.studies import figures

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(figures, "write_run_figures", interrupted)
    out = tmp_path / "run"
    assert main(["run", "thesis_ch3", "--set", "duration=0.5", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "stopped while writing the figures" in err and str(out) in err
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["complete"] is False and metrics["interrupted"] is True
    assert (out / "log.npz").is_file() and verify_run_folder(out) == []
