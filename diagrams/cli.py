"""Command line: `contour run SCENARIO`, `contour study-derivative`, ...

Errors in the input are printed as one line naming the field, without a traceback, and
exit with a code of their own (2); a diverged simulation keeps its logs and exits 3.
"""

import argparse
import sys
from pathlib import Path

from diagrams.build import SimulationInterrupted, build_diagram, simulate
from diagrams.outputs import (
    EXIT_BAD_INPUT,
    EXIT_DIVERGED,
    EXIT_INTERRUPTED,
    write_diagram_picture,
    write_run,
)
from diagrams.scenario import ScenarioError, load_scenario


def run_scenario(name: str, overrides: list[str], out_dir: Path, figures: bool = True) -> dict:
    """Simulates one scenario and writes its folder; returns its metrics."""
    from diagrams.studies.figures import write_chapter3_figures  # matplotlib only when plotting

    scenario = load_scenario(name, overrides)
    built = build_diagram(scenario)
    try:
        result = simulate(scenario, built)
    except SimulationInterrupted as interrupted:  # keep what was simulated, then stop
        write_run(interrupted.result, scenario, out_dir)
        raise
    metrics = write_run(result, scenario, out_dir)
    write_diagram_picture(built.diagram.GetGraphvizString(), out_dir)
    if figures:
        write_chapter3_figures(result.logs, scenario.wall.geometry(), out_dir)
    return metrics


def _summary(name: str, metrics: dict) -> str:
    """The run's row (metrics.json `row`), named as in every table, and what is not ok."""
    from diagrams.studies.runner import status_message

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
    lines.append(
        f"  {metrics['simulated_time']:.1f} s simulated ({metrics['real_time_factor']:.1f}x "
        "real time)"
    )
    return "\n".join(lines)


def _cmd_run(args) -> int:
    out_dir = Path(args.out or Path("out") / Path(args.scenario).stem)
    metrics = run_scenario(args.scenario, args.set, out_dir, figures=not args.no_figures)
    print(_summary(args.scenario, metrics))
    print(f"  wrote {out_dir}/")
    if not metrics["complete"]:
        print(f"error: {metrics['diverged']}; logs up to then are in {out_dir}", file=sys.stderr)
        return EXIT_DIVERGED
    return 0


def _runner_options(args) -> dict:
    """The runner's flags (_add_runner_flags) as runner.run_jobs' keyword arguments."""
    scheduler = args.scheduler or (f"local:{args.dask_local}" if args.dask_local else None)
    return {"workers": args.workers, "scheduler": scheduler, "retry_failed": args.retry_failed}


def _add_runner_flags(parser, out_help: str) -> None:
    """--out, --workers, --scheduler / --dask-local, --retry-failed: every study's."""
    parser.add_argument("--out", help=out_help)
    parser.add_argument("--workers", type=int, default=2, help="local worker processes")
    on_dask = parser.add_mutually_exclusive_group()
    on_dask.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler")
    on_dask.add_argument(
        "--dask-local", type=int, metavar="N", help="run on a local Dask cluster of N processes"
    )
    parser.add_argument(
        "--retry-failed", action="store_true", help="rerun the runs recorded as failed"
    )


def _cmd_ablate(args) -> int:
    from diagrams.studies.ablation import main as ablation_main

    return ablation_main(args.plan, args.out, **_runner_options(args))


def _cmd_figures(args) -> int:
    from diagrams.studies.figures import regenerate

    written = regenerate(args.folder)
    print(f"wrote {len(written)} figures in {args.folder}")
    return 0


def _cmd_reproduce(args) -> int:
    from diagrams.studies.reproduce import main as reproduce_main

    return reproduce_main(args.out, args.workers, args.claim_robustness)


def _cmd_study_derivative(args) -> int:
    from diagrams.studies.derivative_study import main as study_main

    return study_main(args.out, **_runner_options(args))


def _cmd_calibrate(args) -> int:
    from diagrams.studies.calibration import main as calibration_main

    return calibration_main(args.out, **_runner_options(args))


def _cmd_study_claims(args) -> int:
    from diagrams.studies.claim_robustness import main as claims_main

    return claims_main(args.out, args.calibration, **_runner_options(args))


def _cmd_sweep(args) -> int:
    from diagrams.studies.sweep import main as sweep_main

    return sweep_main(args.file, args.out, **_runner_options(args))


def _cmd_benchmark(args) -> int:
    from diagrams.studies.benchmark import main as benchmark_main

    return benchmark_main(args.suite, args.out, **_runner_options(args))


def _cmd_tune(args) -> int:
    from diagrams.studies.tuning import main as tuning_main

    return tuning_main(args.out, args.budget, **_runner_options(args))


def _cmd_catalogue_errors(args) -> int:
    from diagrams.catalogue import main as catalogue_main

    return catalogue_main(main, args.out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="contour", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("run", help="simulate a scenario and write its folder")
    run.add_argument("scenario", help="a scenario name (e.g. thesis_ch3) or a YAML file")
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override one field, e.g. --set wall.k_wall=2e5 (repeatable)",
    )
    run.add_argument("--out", help="output folder (default: out/<scenario>)")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.set_defaults(handler=_cmd_run)
    ablate = commands.add_parser("ablate", help="run named variants of a scenario, compared")
    ablate.add_argument("plan", help="an ablation YAML file (e.g. ablations/feedforward.yaml)")
    _add_runner_flags(ablate, "output folder (default: out/<file stem>)")
    ablate.set_defaults(handler=_cmd_ablate)
    figures = commands.add_parser(
        "figures", help="regenerate a run folder's figures from its log.npz and scenario.yaml"
    )
    figures.add_argument("folder", help="a run folder, or a `contour reproduce` folder")
    figures.set_defaults(handler=_cmd_figures)
    reproduce = commands.add_parser(
        "reproduce", help="both thesis experiments, every figure, and report.md"
    )
    reproduce.add_argument("--out", default="out/reproduce", help="output folder")
    reproduce.add_argument("--workers", type=int, default=2, help="worker processes")
    reproduce.add_argument(
        "--claim-robustness",
        metavar="FILE",
        help="a claim study's claim_robustness.json: the report shows its shares",
    )
    reproduce.set_defaults(handler=_cmd_reproduce)
    study = commands.add_parser("study-derivative", help="the derivative-filter stability study")
    _add_runner_flags(study, "folder for the table and figure (default: out; docs to regenerate)")
    study.set_defaults(handler=_cmd_study_derivative)
    calibrate = commands.add_parser(
        "calibrate",
        help="calibrate friction, start pose and derivative cut-off against chapter 3",
    )
    _add_runner_flags(calibrate, "folder for the table, JSON and figure (default: out)")
    calibrate.set_defaults(handler=_cmd_calibrate)
    claims = commands.add_parser(
        "study-claims",
        help="judge the thesis claims at every admissible calibration setting",
    )
    _add_runner_flags(claims, "folder for the table and JSON (default: out)")
    claims.add_argument("--calibration", help="a calibration.json (default: out/calibration.json)")
    claims.set_defaults(handler=_cmd_study_claims)
    sweep = commands.add_parser(
        "sweep", help="run a parameter sweep into a results table and a figure"
    )
    sweep.add_argument("file", help="a sweep YAML file (e.g. sweeps/fuzzy_advantage.yaml)")
    _add_runner_flags(sweep, "output folder (default: out/<file stem>)")
    sweep.set_defaults(handler=_cmd_sweep)
    benchmark = commands.add_parser(
        "benchmark", help="every controller on every case of a suite, and a leaderboard"
    )
    benchmark.add_argument("suite", help="a suite YAML file (e.g. benchmarks/suites/default.yaml)")
    _add_runner_flags(benchmark, "output folder (default: out/benchmark/<file stem>)")
    benchmark.set_defaults(handler=_cmd_benchmark)
    tune = commands.add_parser(
        "tune", help="choose the benchmark controllers' gains, one procedure for all"
    )
    tune.add_argument(
        "--budget", type=int, default=24, help="runs per tunable controller (default: 24)"
    )
    _add_runner_flags(tune, "folder for the tuning's table (default: out/tuning)")
    tune.set_defaults(handler=_cmd_tune)
    catalogue = commands.add_parser(
        "catalogue-errors", help="try every catalogued bad input; write docs/bad_inputs.md"
    )
    catalogue.add_argument("--out", default="docs", help="folder for bad_inputs.md")
    catalogue.set_defaults(handler=_cmd_catalogue_errors)
    args = parser.parse_args(argv)
    try:
        return args.handler(args)
    except ScenarioError as error:
        print(f"error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except SimulationInterrupted as interrupted:
        print(f"stopped: {interrupted}; the logs up to then are written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except KeyboardInterrupt:  # a study: the runner has said what its table keeps
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
