"""Command line: `contour run SCENARIO`, `contour study-derivative`, ...

Errors in the input are printed as one line naming the field (or the missing file),
without a traceback, and exit with a code of their own (2); a diverged simulation keeps
its logs and exits 3. Output into a pipe closed early (`contour ... | head`) exits 1
quietly.
"""

import argparse
import math
import os
import sys
import time
from pathlib import Path

from contour_tracking.diagrams import plugins
from contour_tracking.diagrams.build import SimulationInterrupted, build_diagram, simulate
from contour_tracking.diagrams.export import FORMATS, ExportError, export_folder
from contour_tracking.diagrams.log_schema import LogError
from contour_tracking.diagrams.outputs import (
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    RUN_FILES,
    KeptInterrupt,
    OutputError,
    RunFolder,
    finish_run,
    not_rebuildable,
    read_metrics,
    run_manifest,
    verify_run_folder,
    write_diagram_picture,
    write_run,
    write_run_logs,
)
from contour_tracking.diagrams.replay import replay_folder, write_replay
from contour_tracking.diagrams.scenario import ScenarioError, load_scenario
from contour_tracking.diagrams.studies.progress import Progress, duration_text

EXIT_BROKEN_PIPE = 1  # stdout closed early (`contour ... | head`): Python's code for EPIPE
PROGRESS_DELAY = 3.0  # s of wall time after which a run shows its progress off a terminal


class CommandError(Exception):
    """A command's arguments that cannot be used (not the scenario's): one line, exit 2."""


class SimulationProgress(Progress):
    """One run's progress in simulated seconds, for simulate's `progress` hook (called
    with the simulated time): on a terminal from the start, redrawn in place; elsewhere
    only once the run has taken `delay` seconds of wall time, a line every 5 %."""

    def __init__(self, duration: float, stream=None, delay: float | None = None):
        self.duration = duration
        self.delay = PROGRESS_DELAY if delay is None else delay
        stream = stream or sys.stderr
        tty = hasattr(stream, "isatty") and stream.isatty()
        super().__init__(total=max(round(duration * 1000), 1), stream=stream, enabled=tty)

    def __call__(self, simulated: float) -> None:
        self.done = min(max(round(simulated * 1000), 0), self.total)  # ms simulated
        if not self.enabled and time.perf_counter() - self.start >= self.delay:
            self.enabled = True  # off a terminal (a terminal's is on from the start)
        if self.enabled:
            self._draw()

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        simulated = self.done / 1000
        factor = simulated / elapsed if simulated and elapsed > 0 else math.nan
        left = (self.duration - simulated) / factor if simulated else math.nan
        filled = int(self.WIDTH * self.done / self.total)
        bar = "#" * filled + "." * (self.WIDTH - filled)
        factor_text = f"{factor:.2g}x" if math.isfinite(factor) else "?x"
        return (
            f"[{bar}] {simulated:.1f}/{self.duration:.1f} s simulated, {factor_text} real "
            f"time, {duration_text(elapsed)} elapsed, ETA {duration_text(left)}"
        )


def prepare_out(out_dir: Path, overwrite: bool) -> RunFolder:
    """The run's folder, opened before the run is simulated (RunFolder.open: locked,
    checked as check_out_dir says, its staging folder made); a refusal is a CommandError
    (`--out DIR: ...`)."""
    folder = RunFolder(out_dir, overwrite=overwrite)
    try:
        folder.open()
    except OutputError as error:
        raise CommandError(f"--out {error}") from None
    return folder


FIGURE_FORMATS = ("png", "svg", "pdf")


def run_scenario(
    name: str,
    overrides: list[str],
    out_dir: Path,
    figures: bool = True,
    overwrite: bool = False,
    progress: bool = True,
    fmt: str = "png",
) -> dict:
    """Simulates one scenario and writes its folder; returns its metrics. The folder is
    checked (prepare_out) after the scenario loads and before it is simulated; with
    `progress`, a run shows its progress on stderr (SimulationProgress)."""
    from contour_tracking.diagrams.studies.figures import (
        write_run_figures,  # matplotlib only when plotting
    )

    scenario = load_scenario(name, overrides)
    folder = prepare_out(out_dir, overwrite)
    with folder as staging:  # replaces out_dir whole at the end, or leaves it as it was
        built = build_diagram(scenario)
        bar = SimulationProgress(scenario.duration) if progress else None
        try:
            result = simulate(scenario, built, progress=bar)
        except SimulationInterrupted as interrupted:  # keep what was simulated, then stop
            write_run(interrupted.result, scenario, staging)
            folder.keep_incomplete()  # promoted to out_dir as the exception leaves the with
            interrupted.written = out_dir
            raise
        finally:
            if bar is not None:
                bar.close()  # end the bar's line before anything else is printed
        metrics = write_run_logs(result, scenario, staging)  # log.npz, scenario.yaml
        try:
            write_diagram_picture(built.diagram, staging, built.layout)
            if figures and result.logs["t"].size:  # a run stopped at its first step: none
                write_replay(result.logs, scenario, staging / "replay.html")
                write_run_figures(result.logs, scenario, staging, fmt)
        except KeyboardInterrupt:  # the simulation is done: keep it, say the rest is not
            finish_run(staging, {**metrics, "complete": False, "interrupted": True})
            folder.keep_incomplete()
            raise KeptInterrupt(
                f"stopped while writing the figures; the logs and metrics are in {out_dir} "
                "(complete: false; `contour figures` draws the rest)"
            ) from None
        return finish_run(staging, metrics)  # metrics.json last: it lists the others


def _summary(name: str, metrics: dict) -> str:
    """The run's row (metrics.json `row`), named as in every table, and what is not ok."""
    from contour_tracking.diagrams.studies.runner import status_message

    row = metrics["row"]
    cells = [f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()]
    lines = [f"{name}: " + ", ".join(cells[:7]), "  " + ", ".join(cells[7:])]
    if status_message(metrics) or row["status"] != "ok":
        lines.append(f"  warning: status {row['status']}: {status_message(metrics)}")
    saturation = metrics["torque_saturation"]
    if any(saturation):
        lines.append(
            f"  the motors clamp the torque command in {saturation[0]:.1%} (base) and "
            f"{saturation[1]:.1%} (elbow) of the samples"
        )
    factor = metrics["real_time_factor"]  # None when the wall time rounds to 0
    factor_text = "?" if factor is None else f"{factor:.1f}"
    lines.append(f"  {metrics['simulated_time']:.1f} s simulated ({factor_text}x real time)")
    return "\n".join(lines)


def _cmd_run(args) -> int:
    out_dir = Path(args.out or Path("out") / Path(args.scenario).stem)
    metrics = run_scenario(
        args.scenario,
        args.set,
        out_dir,
        figures=not args.no_figures,
        overwrite=args.overwrite,
        fmt=args.format,
    )
    print(_summary(args.scenario, metrics))
    print(f"  wrote {out_dir}/")
    if not metrics["complete"]:
        print(f"error: {metrics['diverged']}; logs up to then are in {out_dir}", file=sys.stderr)
        return EXIT_DIVERGED
    return 0


def _runner_options(args) -> dict:
    """The runner's flags (_add_runner_flags) as runner.run_jobs' keyword arguments."""
    local = args.dask_local is not None  # --dask-local 0 too: refused, not ignored
    scheduler = args.scheduler or (f"local:{args.dask_local}" if local else None)
    return {"workers": args.workers, "scheduler": scheduler, "retry_failed": args.retry_failed}


def _add_overrides(parser, help: str) -> None:
    """--set KEY=VALUE, repeatable: scenario field overrides."""
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=help)


def _add_runner_flags(parser, out_help: str) -> None:
    """--out, --workers, --scheduler / --dask-local, --retry-failed: every study's."""
    parser.add_argument("--out", help=out_help)
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    on_dask = parser.add_mutually_exclusive_group()
    on_dask.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on this Dask scheduler (default: none, local worker processes)",
    )
    on_dask.add_argument(
        "--dask-local",
        type=int,
        metavar="N",
        help="run on a local Dask cluster of N processes (default: none, local worker processes)",
    )
    parser.add_argument(
        "--retry-failed", action="store_true", help="rerun the runs recorded as failed"
    )


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """--help shows every option's default: argparse's `(default: 2)`, `(default: off)`
    for a flag, or the help's own words where None or [] mean something (`(default:
    out/<scenario>)`)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "(default" in text or not action.option_strings or action.default is None:
            return text
        if action.default is argparse.SUPPRESS or action.default == []:
            return text
        if action.default is False:
            return f"{text} (default: off)"
        return super()._get_help_string(action)


def _cmd_ablate(args) -> int:
    from contour_tracking.diagrams.studies.ablation import main as ablation_main

    return ablation_main(args.plan, args.out, **_runner_options(args))


def _cmd_figures(args) -> int:
    from contour_tracking.diagrams.studies.figures import regenerate

    folder = Path(args.folder)
    reproduce = (folder / "thesis_ch3").is_dir() and (folder / "thesis_ch4").is_dir()
    for run in [folder / "thesis_ch3", folder / "thesis_ch4"] if reproduce else [folder]:
        _check_run_folder(run)
        _say_controller(run)
    if reproduce:  # figures/ redrawn in a copy that replaces it whole, as a run's folder
        with RunFolder(folder / "figures", overwrite=True, copy_existing=True) as staging:
            written = regenerate(folder, fmt=args.format, into=staging)
    elif run_manifest(folder) is None:  # written before run folders listed their files
        try:
            written = regenerate(folder, fmt=args.format)
        except KeyboardInterrupt:
            raise KeptInterrupt(
                f"interrupted: the figures in {folder} are each whole, redrawn or as they "
                "were; its log and scenario are untouched; the same command redraws them all"
            ) from None
    else:  # redrawn in a copy, listed in metrics.json, the folder replaced whole
        with RunFolder(folder, overwrite=True, copy_existing=True) as staging:
            written = regenerate(staging, fmt=args.format)
            finish_run(staging, read_metrics(staging))
    print(f"wrote {len(written)} figures in {args.folder}")
    return 0


def _check_run_folder(run: Path, action: str = "draw its figures", rewrites: str = "") -> None:
    """A run folder whose metrics.json lists its files holds exactly them
    (verify_run_folder; but `rewrites`, the file the command writes anew), or
    CommandError. Not checked: a bare log.npz and scenario.yaml, or a folder written
    before run folders listed their files."""
    if not run.is_dir():
        raise CommandError(f"{run}: not a folder; give a run folder (`contour run --out`)")
    if run_manifest(run) is None:
        if not (run / "log.npz").is_file():
            raise CommandError(f"{run}: not a run folder (no metrics.json, no log.npz)")
        return
    problems = [p for p in verify_run_folder(run) if not rewrites or not p.startswith(rewrites)]
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise CommandError(
            f"{run}: {problems[0]}{more}; its files are not one run's: run it again "
            f"rather than {action}"
        )


def _cmd_replay(args) -> int:
    folder = Path(args.folder)
    _check_run_folder(folder, "replay it", rewrites="replay.html:")
    _say_controller(folder)
    if run_manifest(folder) is None:  # written before run folders listed their files
        written = replay_folder(folder)
    else:  # written in a copy, listed in metrics.json, the folder replaced whole
        with RunFolder(folder, overwrite=True, copy_existing=True) as staging:
            replay_folder(staging)
            finish_run(staging, read_metrics(staging))
        written = folder / "replay.html"
    print(f"wrote {written}")
    return 0


def _say_controller(folder: Path) -> None:
    """Names the controller that ran in a run folder (its metrics.json), and says in one
    line when the folder cannot rebuild it."""
    try:
        ran = read_metrics(folder).get("controller")
    except (OSError, ValueError):
        return  # the folder's own checks report it
    if not ran:
        return
    print(f"controller: {ran['name']}")
    if not ran.get("rebuildable", True):
        print(f"note: {not_rebuildable(ran)}", file=sys.stderr)


def _cmd_export(args) -> int:
    _check_run_folder(Path(args.folder), "export its log")
    for path in export_folder(args.folder, args.format):
        print(f"wrote {path}")
    return 0


def _cmd_reproduce(args) -> int:
    from contour_tracking.diagrams.studies.reproduce import main as reproduce_main

    return reproduce_main(args.out, args.workers, args.claim_robustness)


def _cmd_study_derivative(args) -> int:
    from contour_tracking.diagrams.studies.derivative_study import main as study_main

    return study_main(args.out, **_runner_options(args))


def _cmd_study_peers(args) -> int:
    from contour_tracking.diagrams.studies.runner import check_count
    from contour_tracking.diagrams.studies.tuner_peers import main as peers_main

    check_count("--passes", args.passes)
    if args.settings is not None:
        check_count("--settings", args.settings)
    return peers_main(
        args.out, args.passes, args.settings, args.calibration, **_runner_options(args)
    )


def _cmd_study_approach(args) -> int:
    from contour_tracking.diagrams.studies.approach_study import main as study_main

    return study_main(args.sweeps or None, args.out, **_runner_options(args))


def _cmd_calibrate(args) -> int:
    from contour_tracking.diagrams.studies.calibration import main as calibration_main

    return calibration_main(args.out, **_runner_options(args))


def _cmd_study_claims(args) -> int:
    from contour_tracking.diagrams.studies.claim_robustness import main as claims_main

    return claims_main(args.out, args.calibration, args.set, **_runner_options(args))


def _cmd_convergence(args) -> int:
    from contour_tracking.diagrams.studies.convergence import main as convergence_main

    return convergence_main(args.out, **_runner_options(args))


def _cmd_sweep(args) -> int:
    from contour_tracking.diagrams.studies.sweep import main as sweep_main

    return sweep_main(args.file, args.out, **_runner_options(args))


def _cmd_study_loop_limits(args) -> int:
    from contour_tracking.diagrams.studies.loop_limits import main as study_main

    return study_main(args.out_dir, args.doc)


def _cmd_benchmark(args) -> int:
    from contour_tracking.diagrams.studies.benchmark import main as benchmark_main

    return benchmark_main(args.suite, args.out, **_runner_options(args))


def _cmd_tune(args) -> int:
    from contour_tracking.diagrams.studies.tuning import main as tuning_main

    return tuning_main(args.out, args.budget, args.suite, **_runner_options(args))


def _cmd_stability(args) -> int:
    import json

    from contour_tracking.diagrams.outputs import atomic_write, atomic_write_text
    from contour_tracking.diagrams.stability import analyse, figure, summary

    scenario = load_scenario(args.scenario, args.set)
    at = scenario.duration if args.at is None else args.at
    if not 0.0 < at <= scenario.duration:
        raise CommandError(
            f"--at {args.at}: must be in (0, {scenario.duration:g}] s (the duration)"
        )
    start = load_scenario(args.scenario, [*args.set, *args.start_set]) if args.start_set else None
    try:
        analysis = analyse(
            scenario,
            at,
            method=args.method,
            start=start,
            friction=args.friction,
            zero=tuple(args.start_zero),
        )
    except ValueError as error:
        raise CommandError(f"--start-zero {' '.join(args.start_zero)}: {error}") from None
    out = Path(args.out or f"out/stability/{Path(args.scenario).stem}")
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps({"scenario": args.scenario, "set": args.set, **analysis.as_dict()}, indent=1)
    atomic_write_text(out / "stability.json", text + "\n")
    title = f"{args.scenario}, t = {analysis.time:g} s ({analysis.phase})"
    atomic_write(out / "stability.png", lambda tmp: figure(analysis, tmp, title))
    print(summary(analysis))
    print(f"wrote {out}/stability.json and stability.png")
    return 0


def _cmd_stability_map(args) -> int:
    from contour_tracking.diagrams.studies.stability_map import MapError
    from contour_tracking.diagrams.studies.stability_map import main as map_main

    try:
        return map_main(
            args.scenario,
            args.vary,
            args.out,
            args.at,
            args.start_set,
            args.set,
            args.friction,
            args.name,
            args.start_zero,
            args.at_s,
            **_runner_options(args),
        )
    except MapError as error:
        raise CommandError(str(error)) from None


def _cmd_stability_adaptation(args) -> int:
    from contour_tracking.diagrams.studies.stability_map import MapError, adaptation_main

    scenario = load_scenario(args.scenario, args.set)
    if not 0.0 < args.at <= scenario.duration:
        raise CommandError(
            f"--at {args.at}: must be in (0, {scenario.duration:g}] s (the duration)"
        )
    try:
        return adaptation_main(args.scenario, args.out, args.at, args.start_set, args.set)
    except MapError as error:
        raise CommandError(str(error)) from None


def _cmd_identify(args) -> int:
    from contour_tracking.diagrams.identification import LogError
    from contour_tracking.diagrams.studies import identify

    out = Path(args.out or "out/identify")
    try:
        if args.self_test:
            rows = identify.self_test(args.self_test, out, args.seeds, **_runner_options(args))
            (out / "identify.md").write_text(identify.summary(rows), encoding="utf-8")
            print(identify.summary(rows), end="")
            return 0
        if not args.log or not args.fit:
            raise CommandError("identify: give LOG and --fit (or --self-test)")
        warnings = identify.identify(
            args.log, args.scenario, args.fit, out, args.columns, args.validate, args.output_error
        )
    except LogError as error:
        raise CommandError(str(error)) from None
    for warning in warnings:
        print(f"warning: {warning}", file=sys.stderr)
    print(f"wrote {out}/identified.yaml, identify.md, identify.png")
    return 0


def _cmd_catalogue_errors(args) -> int:
    from contour_tracking.diagrams.catalogue import main as catalogue_main

    return catalogue_main(main, args.out)


def build_parser() -> argparse.ArgumentParser:
    """The `contour` command's parser, a subparser per command."""
    parser = argparse.ArgumentParser(
        prog="contour", description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    subparsers = parser.add_subparsers(dest="command", required=True)

    # Every command loads the plug-ins it is given (diagrams/plugins.py) before it reads
    # a scenario, so their tags work wherever a built-in's does.
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE",
        help="a module or .py file that registers controllers, feedforward choices or "
        "contours (repeatable; installed packages' entry points load by themselves) "
        "(default: none)",
    )

    def command(name: str, help: str) -> argparse.ArgumentParser:
        return subparsers.add_parser(
            name, help=help, formatter_class=HelpFormatter, parents=[common]
        )

    run = command("run", "simulate a scenario and write its folder")
    run.add_argument("scenario", help="a scenario name (e.g. thesis_ch3) or a YAML file")
    _add_overrides(
        run,
        "override one field, a YAML value in the field's unit as in a scenario file, "
        "e.g. --set wall.k_wall=2e5 (N/m) or --set duration=5 (s); repeatable (default: "
        "none, the scenario as it is)",
    )
    run.add_argument("--out", help="output folder (default: out/<scenario>)")
    run.add_argument(
        "--overwrite",
        action="store_true",
        help="replace a previous run's files in a non-empty --out (" + ", ".join(RUN_FILES) + ")",
    )
    run.add_argument("--no-figures", action="store_true", help="skip the figures and replay.html")
    run.add_argument("--format", choices=FIGURE_FORMATS, default="png", help="the figures' format")
    run.set_defaults(handler=_cmd_run)
    ablate = command("ablate", "run named variants of a scenario, compared")
    ablate.add_argument("plan", help="an ablation YAML file (e.g. ablations/feedforward.yaml)")
    _add_runner_flags(ablate, "output folder (default: out/<file stem>)")
    ablate.set_defaults(handler=_cmd_ablate)
    figures = command(
        "figures", "regenerate a run folder's figures from its log.npz and scenario.yaml"
    )
    figures.add_argument("folder", help="a run folder, or a `contour reproduce` folder")
    figures.add_argument(
        "--format", choices=FIGURE_FORMATS, default="png", help="the figures' format"
    )
    figures.set_defaults(handler=_cmd_figures)
    replay = command("replay", "write a run folder's replay.html from its log alone")
    replay.add_argument("folder", help="a run folder (its log.npz and scenario.yaml)")
    replay.set_defaults(handler=_cmd_replay)
    export = command("export", "a run folder's log as CSV or MATLAB, every signal with its unit")
    export.add_argument("folder", help="a run folder (its log.npz); the file is written there")
    export.add_argument(
        "--format",
        choices=FORMATS,
        default="csv",
        help="csv: log.csv, a column per signal column, the unit in its header (q1 [rad]); "
        "mat: log.mat, a variable per signal and a `units` struct (needs scipy)",
    )
    export.set_defaults(handler=_cmd_export)
    reproduce = command("reproduce", "both thesis experiments, every figure, and report.md")
    reproduce.add_argument("--out", default="out/reproduce", help="output folder")
    reproduce.add_argument("--workers", type=int, default=2, help="worker processes")
    reproduce.add_argument(
        "--claim-robustness",
        metavar="FILE",
        help="a claim study's claim_robustness.json: the report shows its shares (default: "
        "none, no shares)",
    )
    reproduce.set_defaults(handler=_cmd_reproduce)
    study = command("study-derivative", "the derivative-filter stability study")
    _add_runner_flags(study, "folder for the table and figure (default: out; docs to regenerate)")
    study.set_defaults(handler=_cmd_study_derivative)
    peers = command("study-peers", "the fuzzy tuner against its peers (docs/model.md §16)")
    peers.add_argument("--passes", type=int, default=4, help="passes of the repeated task")
    peers.add_argument(
        "--settings",
        type=int,
        help="admissible settings to run, evenly spread (default: none given, all of them)",
    )
    peers.add_argument(
        "--calibration",
        help="a calibration.json (default: out/calibration.json; the repository's is "
        "docs/calibration.json)",
    )
    _add_runner_flags(peers, "folder for the report and tables (default: out; docs to regenerate)")
    peers.set_defaults(handler=_cmd_study_peers)
    approach = command(
        "study-approach", "first contact through the guarded approach: the two approach sweeps"
    )
    approach.add_argument(
        "sweeps",
        nargs="*",
        help="the line's and the disc's sweep files (default: sweeps/approach_line.yaml "
        "sweeps/approach_disc.yaml)",
    )
    _add_runner_flags(approach, "folder for the tables, doc and figure (default: out)")
    approach.set_defaults(handler=_cmd_study_approach)
    calibrate = command(
        "calibrate", "calibrate friction, start pose and derivative cut-off against chapter 3"
    )
    _add_runner_flags(calibrate, "folder for the table, JSON and figure (default: out)")
    calibrate.set_defaults(handler=_cmd_calibrate)
    claims = command(
        "study-claims", "judge the thesis claims at every admissible calibration setting"
    )
    _add_runner_flags(claims, "folder for the table and JSON (default: out)")
    claims.add_argument("--calibration", help="a calibration.json (default: out/calibration.json)")
    _add_overrides(
        claims,
        "override one field in every run, e.g. --set simulator.accuracy=1e-4; "
        "repeatable (default: none)",
    )
    claims.set_defaults(handler=_cmd_study_claims)
    convergence = command(
        "convergence", "every shipped scenario's numbers at integrator accuracies 1e-3 to 1e-8"
    )
    _add_runner_flags(convergence, "folder for convergence.md and its tables (default: out)")
    convergence.set_defaults(handler=_cmd_convergence)
    sweep = command("sweep", "run a parameter sweep into a results table and a figure")
    sweep.add_argument("file", help="a sweep YAML file (e.g. sweeps/fuzzy_advantage.yaml)")
    _add_runner_flags(sweep, "output folder (default: out/<file stem>)")
    sweep.set_defaults(handler=_cmd_sweep)
    limits = command(
        "study-loop-limits", "docs/sweep_loop_limits.md from the loop-limits sweep's folder"
    )
    limits.add_argument("out_dir", help="the folder of `contour sweep sweeps/loop_limits.yaml`")
    limits.add_argument("--doc", help="the note to write (default: docs/sweep_loop_limits.md)")
    limits.set_defaults(handler=_cmd_study_loop_limits)
    benchmark = command(
        "benchmark", "every controller on every case of a suite, and a leaderboard"
    )
    benchmark.add_argument("suite", help="a suite YAML file (e.g. benchmarks/suites/default.yaml)")
    _add_runner_flags(benchmark, "output folder (default: out/benchmark/<file stem>)")
    benchmark.set_defaults(handler=_cmd_benchmark)
    tune = command("tune", "choose the benchmark controllers' gains, one procedure for all")
    tune.add_argument(
        "suite", nargs="?", help="a suite file naming tuning.train and tuning.test suites"
    )
    tune.add_argument("--budget", type=int, default=24, help="trials per tunable controller")
    _add_runner_flags(tune, "folder for the tuning's table (default: out/tuning)")
    tune.set_defaults(handler=_cmd_tune)
    stab = command("stability", "eigenvalues of the sampled loop at an operating point")
    stab.add_argument("scenario", help="a scenario name (e.g. thesis_ch3) or a YAML file")
    _add_overrides(
        stab,
        "override one field, as for `contour run` (default: none)",
    )
    stab.add_argument("--at", type=float, help="operating time [s] (default: the duration)")
    stab.add_argument(
        "--start-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="overrides of the run whose state is the operating point's first "
        "guess, e.g. controller.k_Df=0 (default: none, the scenario's own run)",
    )
    stab.add_argument(
        "--start-zero",
        action="append",
        default=[],
        metavar="NAME",
        help="a state (name ending, e.g. memory.d_F) set to 0 in the first guess (default: none)",
    )
    stab.add_argument(
        "--method",
        choices=("auto", "fd", "autodiff"),
        default="auto",
        help="Jacobian: AutoDiff when every system converts (auto), else FD",
    )
    stab.add_argument(
        "--out", help="folder for stability.json and .png (default: out/stability/<scenario>)"
    )
    stab.add_argument(
        "--friction",
        choices=("slip", "stick"),
        default="slip",
        help="the joint friction linearised sliding (slope 0) or at its tanh at q̇ "
        "(at rest the stick region) (default: slip)",
    )
    stab.set_defaults(handler=_cmd_stability)
    smap = command("stability-map", "predicted stable region beside the simulated verdicts")
    smap.add_argument("scenario", help="a scenario name (e.g. thesis_ch3) or a YAML file")
    smap.add_argument(
        "--vary",
        action="append",
        required=True,
        metavar="FIELD=V1,V2,...",
        help="a field and its grid values; at most twice (default: none; required)",
    )
    _add_overrides(
        smap,
        "override one field in every run (default: none)",
    )
    smap.add_argument(
        "--start-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="as for `contour stability` (default: none)",
    )
    smap.add_argument(
        "--start-zero",
        action="append",
        default=[],
        metavar="NAME",
        help="where the start run finds no rest point, a second guess: the own state "
        "with this state (name ending, e.g. memory.d_F) set to 0 (default: none)",
    )
    smap.add_argument("--at", type=float, default=8.0, help="operating time [s], at rest")
    smap.add_argument(
        "--at-s",
        type=float,
        metavar="S",
        help="instead of --at: sliding, at the first sample at which each run's tip "
        "reaches arc length S [m], judged by the frozen-time Jacobian (default: none)",
    )
    smap.add_argument(
        "--name",
        default="stability_map",
        help="the map's files: OUT/NAME.md, NAME.png, NAME/ (default: stability_map)",
    )
    _add_runner_flags(smap, "folder for stability.md, the map and its table (default: out)")
    smap.add_argument(
        "--friction",
        choices=("slip", "stick"),
        default="slip",
        help="the joint friction linearised sliding (slope 0) or at its tanh at q̇ "
        "(at rest the stick region) (default: slip)",
    )
    smap.set_defaults(handler=_cmd_stability_map)
    adapt = command("stability-adaptation", "the tuner's adaptation time scale against the loop's")
    adapt.add_argument("scenario", help="a scenario with the fuzzy tuner (e.g. thesis_ch4)")
    _add_overrides(
        adapt,
        "override one field (default: none)",
    )
    adapt.add_argument(
        "--start-set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="as for `contour stability` (default: none)",
    )
    adapt.add_argument(
        "--at", type=float, default=8.0, help="operating time [s], at rest (default: 8)"
    )
    adapt.add_argument(
        "--out", help="folder for stability_adaptation.md and stability.md (default: out)"
    )
    adapt.set_defaults(handler=_cmd_stability_adaptation)

    ident = command("identify", "fit friction, damping and the wall's k, k_b to a measured log")
    ident.add_argument("log", nargs="?", help="log.npz, log.csv, or a CSV with --columns")
    ident.add_argument(
        "--scenario",
        help="the arm, wall and v_s the log was taken with (default: LOG's run folder's "
        "scenario.yaml, when LOG is a run folder's log.npz)",
    )
    ident.add_argument(
        "--fit",
        help="parameters, e.g. Fc1,Fc2,B1,B2,k_wall,k_b_wall,v_s=1e-4:1e-2 (default: none; "
        "required with LOG)",
    )
    ident.add_argument(
        "--columns",
        help="a column map YAML for a foreign CSV, docs/model.md §20.1 (default: none, the "
        "project's own log)",
    )
    ident.add_argument(
        "--output-error",
        default="open",
        metavar="FORM",
        help="how the output-error fields (v_s, tau_s, n_hc, k_hc, alpha_hc; each with "
        "NAME=LO:HI where its range is open-ended) are simulated: open, the log's τ "
        "replayed, or closed, the scenario's controller in the loop (default: open)",
    )
    ident.add_argument("--validate", help="a second log: the fit shown on it (default: none)")
    ident.add_argument(
        "--self-test",
        metavar="SCENARIO",
        help="simulate, perturb, recover (default: none, identify LOG)",
    )
    ident.add_argument("--seeds", type=int, default=20, help="the self-test's seeds")
    _add_runner_flags(ident, "output folder (default: out/identify)")
    ident.set_defaults(handler=_cmd_identify, workers=1)
    catalogue = command(
        "catalogue-errors", "try every catalogued bad input; write docs/bad_inputs.md"
    )
    catalogue.add_argument("--out", default="docs", help="folder for bad_inputs.md")
    catalogue.set_defaults(handler=_cmd_catalogue_errors)
    return parser


EXIT_WRITE_FAILED = 4  # a file could not be written (disk full, read-only)


def _check_out_place(out) -> None:
    """Before any work: --out must be a folder, or a path a folder can be made at, that
    this process may write. (The run itself still reports a write that fails later.)"""
    if not out:
        return
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise CommandError(f"--out {out}: is a file, not a folder")
    existing = next(p for p in (path, *path.parents) if p.exists())
    if not existing.is_dir():
        raise CommandError(f"--out {out}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise CommandError(f"--out {out}: {existing} is not writable")


def _dispatch(argv) -> int:
    args = build_parser().parse_args(argv)
    try:
        _check_out_place(getattr(args, "out", None))
        plugins.load_installed()
        plugins.load(args.plugin)
        return args.handler(args)
    except (ScenarioError, ExportError, CommandError, OutputError, LogError) as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (
        FileNotFoundError,
        FileExistsError,
        NotADirectoryError,
        IsADirectoryError,
        PermissionError,
    ) as error:
        # An input file or folder that is not there (`contour figures` on a folder
        # without a log), or an output place taken: the file and why, not a traceback.
        where = f"{error.filename}: " if error.filename else ""
        print(f"error: {where}{error.strerror or error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as error:  # a write that fails mid-run: a full or read-only disk
        if isinstance(error, BrokenPipeError):
            raise  # stdout closed: main's own case
        where = f"{error.filename}: " if error.filename else ""
        print(
            f"error: {where}{error.strerror or error} (a run's folder is left as it was; a "
            "study keeps the rows already in its table)",
            file=sys.stderr,
        )
        return EXIT_WRITE_FAILED
    except SimulationInterrupted as interrupted:  # says what it kept, and only that
        kept = (
            f"the logs up to then are written in {interrupted.written}"
            if interrupted.written is not None
            else "nothing of that run was written"
        )
        print(f"stopped: {interrupted}; {kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeptInterrupt as interrupted:  # a run's figures, a study's table: what it kept
        print(interrupted, file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:  # what writes anything says what it kept (KeptInterrupt)
        print(
            "stopped by Ctrl-C or SIGTERM: nothing was written, every output is as it was",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED


def main(argv=None) -> int:
    """The `contour` command: argv (default sys.argv[1:]) → exit code."""
    try:
        try:
            return _dispatch(argv)
        finally:
            sys.stdout.flush()  # here, so that a closed pipe is seen here (below)
    except BrokenPipeError:
        # stdout was closed early (`contour ... | head`). As the Python docs' "Note on
        # SIGPIPE" says: point stdout at devnull, so the interpreter's last flush at exit
        # does not fail again, and exit with Python's code for EPIPE.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE


if (
    __name__ == "__main__"
):  # `python -m contour_tracking.diagrams.cli`: SIGTERM as Ctrl-C, as `contour` has
    from contour_tracking.diagrams.studies.runner import install_signal_handlers

    install_signal_handlers()
    sys.exit(main())
