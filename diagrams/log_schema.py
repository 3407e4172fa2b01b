"""Every logged signal, defined once: name, columns, unit, meaning.

Row k of every log is sample k at t_k (diagrams/build.py, LoggedSignal): the
measurements at t_k and the controller's quantities of its sample k. build checks its
logs against this schema, log.npz carries it (`schema`, JSON: write_log, read_log),
the figures take their
units from it, and the README's table of signals is this table (a test compares them).
"""

import json
import zipfile
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class LogSignal:
    name: str
    columns: tuple[str, ...]  # () for a single column
    unit: str
    meaning: str
    present: str = "always"  # when the signal is logged


LOG_SIGNALS = (
    LogSignal("t", (), "s", "sample time t_k = k·T (T = controller.period)"),
    LogSignal("q", ("q1", "q2"), "rad", "joint angles: q1 from world +x, q2 relative to link 1"),
    LogSignal("x", (), "m", "tool-tip x in the world frame"),
    LogSignal("y", (), "m", "tool-tip y in the world frame"),
    LogSignal(
        "s",
        (),
        "m",
        "the tip's arc length: s of the contour's point closest to the tip (y on the thesis wall)",
    ),
    LogSignal(
        "s_ref", (), "m", "tangential position reference: an arc length along the contour, as s"
    ),
    LogSignal("F_N", (), "N", "the wall's normal force on the tool (> 0 in contact)"),
    LogSignal("F_ref", (), "N", "normal force reference ref_n"),
    LogSignal(
        "F_measured",
        ("x", "y"),
        "N",
        "the force sensor's reading of the contact force, world frame (ideal: F_N·n + F_t·t)",
    ),
    LogSignal(
        "tau_cmd",
        ("base", "elbow"),
        "N·m",
        "the controller's torque command of sample k, held over [t_k, t_k+1)",
    ),
    LogSignal(
        "tau_ff",
        ("base", "elbow"),
        "N·m",
        "the feedforward's joint torque of sample k, added to tau_cmd before the motors",
        "the feedforward has a feedforward_torque output",
    ),
    LogSignal(
        "tau",
        ("base", "elbow"),
        "N·m",
        "the torque the motors apply: tau_cmd (+ tau_ff) clamped at 200, 40 (with "
        "loop.delay_samples or loop.actuator_bandwidth: the delayed, lagged command)",
    ),
    LogSignal(
        "q_measured",
        ("q1", "q2"),
        "rad",
        "the joint angles the controller reads (the encoders', loop.encoder_counts)",
        "the loop measures the state (loop.encoder_counts or loop.velocity_cutoff)",
    ),
    LogSignal(
        "qdot",
        ("q1", "q2"),
        "rad/s",
        "the true joint velocities",
        "the loop measures the state (loop.encoder_counts or loop.velocity_cutoff)",
    ),
    LogSignal(
        "qdot_measured",
        ("q1", "q2"),
        "rad/s",
        "the joint velocities the controller reads (estimated when loop.velocity_cutoff > 0)",
        "the loop measures the state (loop.encoder_counts or loop.velocity_cutoff)",
    ),
    LogSignal(
        "u_pid",
        ("U_PID_V", "U_PID_F"),
        "N",
        "the PID terms of eq. 3.2.10 at sample k",
        "the controller has a u_pid output",
    ),
    LogSignal(
        "e_V",
        (),
        "m/s",
        "tangential velocity error ref_t − t·ṗ at sample k",
        "the controller has a tracking_errors output",
    ),
    LogSignal("e_s", (), "m", "tangential position error s_ref − s"),
    LogSignal("v_n", (), "m/s", "tool-tip speed along the contour's outward normal, ṗ·n"),
    LogSignal(
        "k_V",
        (),
        "N·s/m",
        "feedforward gain on ref_t applied at sample k",
        "the controller has a feedforward_gains input",
    ),
    LogSignal(
        "k_F",
        (),
        "N/N",
        "feedforward gain on ref_n applied at sample k",
        "the controller has a feedforward_gains input",
    ),
    LogSignal(
        "gamma_tau", ("base", "elbow"), "N·m", "Γ of tau (eq. 4.1, Γ(0) = 0; figures 4.6-4.7)"
    ),
    LogSignal(
        "n_hat",
        ("x", "y"),
        "—",
        "the controller's estimated normal n̂ at sample k",
        "the controller estimates its frame",
    ),
    LogSignal(
        "normal_angle_error",
        (),
        "deg",
        "the angle from the contour's normal at the tip to n̂",
        "the controller estimates its frame",
    ),
    LogSignal(
        "gamma",
        ("Γ1", "Γ2"),
        "N",
        "the tuner's Γ(k): Γ1 of U_PID_F, Γ2 of U_PID_V (eq. 4.1)",
        "feedforward is the fuzzy tuner",
    ),
    LogSignal(
        "phase",
        (),
        "—",
        "the guarded approach's phase at sample k: 0 approach, 1 in contact",
        "approach is !GuardedApproach",
    ),
    LogSignal(
        "handover",
        (),
        "—",
        "the handover weight w at sample k: 0 the approach law, 1 the controller's",
        "approach is !GuardedApproach",
    ),
)
SIGNALS = {signal.name: signal for signal in LOG_SIGNALS}
# One column per joint: the SCARA's two as named above, any planar arm's n (docs/model.md §17).
PER_JOINT = {"q", "tau_cmd", "tau", "gamma_tau"}


def check_logs(logs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """`logs`, after checking each signal is in the schema with its columns and every
    always-present signal is there; raises ValueError naming the signal otherwise."""
    for name, values in logs.items():
        signal = SIGNALS.get(name)
        if signal is None:
            raise ValueError(f"log {name!r} is not in the log schema (diagrams/log_schema.py)")
        columns = values.shape[1] if values.ndim == 2 else 0
        if columns != len(signal.columns) and not (name in PER_JOINT and columns >= 2):
            raise ValueError(
                f"log {name!r} has {columns or 1} columns, the schema {len(signal.columns) or 1}"
            )
    missing = [s.name for s in LOG_SIGNALS if s.present == "always" and s.name not in logs]
    if missing:
        raise ValueError(f"logs lack {', '.join(missing)} (always logged, log schema)")
    return logs


def unit(name: str) -> str:
    """The signal's unit, `N·m` for tau."""
    return SIGNALS[name].unit


def label(name: str) -> str:
    """An axis label: the signal's name and unit, `F_N [N]`."""
    return f"{name} [{unit(name)}]"


SCHEMA_KEY = "schema"  # the entry of log.npz that holds the schema of its signals, JSON


def write_log(path, logs: dict[str, np.ndarray]) -> None:
    """log.npz: every signal, and under SCHEMA_KEY their schema entries as JSON."""
    schema = json.dumps([asdict(SIGNALS[name]) for name in logs], ensure_ascii=False)
    np.savez(path, **logs, **{SCHEMA_KEY: np.array(schema)})


# A log.npz written before s was logged names s_ref `y_ref`.
FORMER_NAMES = {"y_ref": "s_ref"}


class LogError(ValueError):
    """A log.npz that cannot be read as a run's log: its path and why, one line."""


def read_log(path) -> dict[str, np.ndarray]:
    """The signals of a log.npz (without its schema entry), checked against the schema;
    LogError when the file is not one (truncated, not an npz, a signal missing).

    An older log is read in today's names: its `y_ref` is s_ref, and the s it lacks is
    s_ref − e_s (the logged s to rounding)."""
    try:
        with np.load(path) as log:
            logs = {FORMER_NAMES.get(key, key): log[key] for key in log.files if key != SCHEMA_KEY}
        if "s" not in logs and {"s_ref", "e_s"} <= logs.keys():
            logs["s"] = logs["s_ref"] - logs["e_s"]
        return check_logs(logs)
    except FileNotFoundError:
        raise
    except (OSError, EOFError, zipfile.BadZipFile, ValueError) as error:
        raise LogError(f"{path}: not a run's log ({error})") from None


def markdown_table() -> str:
    """The schema as the README's table."""
    rows = ["| signal | columns | unit | meaning | logged |", "|---|---|---|---|---|"]
    rows += [
        f"| `{s.name}` | {', '.join(s.columns) or '1'} | {s.unit} | {s.meaning} | {s.present} |"
        for s in LOG_SIGNALS
    ]
    return "\n".join(rows) + "\n"
