"""Writing a run's folder: logs, metrics, scenario, diagram picture. Files appear whole.

Every file is written to a temporary name in the same folder and renamed into place, so
an interrupted run never leaves a file that looks complete.
"""

import json
import os
import shutil
import subprocess
import tempfile
from importlib.metadata import version
from pathlib import Path

from diagrams.build import SimulationResult
from diagrams.log_schema import write_log
from diagrams.metrics import WALL_TIME, compute_metrics, metrics_row
from diagrams.scenario import Scenario, scenario_to_yaml

# Exit codes of the `contour` commands: bad input, and a run that diverged (its logs kept).
EXIT_BAD_INPUT = 2
EXIT_DIVERGED = 3
EXIT_INTERRUPTED = 130  # the shell's code for Ctrl-C


_UMASK = os.umask(0o022)
os.umask(_UMASK)  # read the process umask (setting it is the only way) and restore it


def atomic_write(path: Path, write) -> Path:
    """Calls write(temporary_path), then renames the temporary file to `path`."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual mode
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return path


def atomic_write_text(path: Path, text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text))


def provenance() -> dict:
    """Versions that let a folder's figures be regenerated from the folder alone."""
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).parent,
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        commit = None
    return {
        "project_version": version("contour-tracking"),
        "git_commit": commit,
        "drake_version": version("drake"),
    }


def write_diagram_picture(dot_text: str, out_dir: Path) -> list[Path]:
    """diagram.dot, and diagram.svg when Graphviz's `dot` is installed."""
    written = [atomic_write_text(out_dir / "diagram.dot", dot_text)]
    if shutil.which("dot"):
        svg = subprocess.run(
            ["dot", "-Tsvg"], input=dot_text, capture_output=True, text=True, check=True
        ).stdout
        written.append(atomic_write_text(out_dir / "diagram.svg", svg))
    return written


def write_run(result: SimulationResult, scenario: Scenario, out_dir: Path) -> dict:
    """log.npz, metrics.json and scenario.yaml; returns the metrics. metrics.json's `row`
    is the run's row as every study's table names it (diagrams.metrics.ROW)."""
    out_dir = Path(out_dir)
    atomic_write(out_dir / "log.npz", lambda tmp: write_log(tmp, result.logs))
    metrics = compute_metrics(result.logs, diverged=result.diverged is not None)
    simulated = float(result.logs["t"][-1]) if result.logs["t"].size else 0.0
    metrics.update(
        complete=result.complete,
        diverged=None if result.diverged is None else str(result.diverged),
        interrupted=result.interrupted,
        simulated_time=simulated,
        wall_clock_time=result.wall_time,
        real_time_factor=simulated / result.wall_time if result.wall_time > 0 else None,
        provenance=provenance(),
        row={**metrics_row(metrics), WALL_TIME: result.wall_time},
    )
    atomic_write_text(out_dir / "metrics.json", json.dumps(metrics, indent=2) + "\n")
    atomic_write_text(out_dir / "scenario.yaml", scenario_to_yaml(scenario))
    return metrics
