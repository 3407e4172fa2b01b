"""Scenario → Drake diagram → simulation → logs as arrays.

`build_diagram` assembles the thesis's closed loop from a `Scenario`; `simulate` runs it
and returns the logs (pure: no files). Subsystems are named, so the logs, the plots and
the diagram picture use the same names:

    arm (MultibodyPlant, joint friction inside) ─state─► wall
        ▲  ▲                                              │ │
        │  └──────────── contact_joint_torque ────────────┘ │ tool_tip_force
        │                                                   ▼
        │                                             sensor (force_measured)
        └──joint_torque_command── controller ◄── references, feedforward
                                        └─u_pid, tracking_errors─► feedforward (fuzzy)

The wall's normal_contact_force, the true F_N, goes to the logs and metrics only; a
controller reads the sensor.
"""

import math
import signal
import threading
import time
from collections import deque
from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.multibody.plant import MultibodyPlant
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import Adder, LogVectorOutput, Multiplexer, VectorLogSink

from contour_tracking.diagrams.log_schema import check_logs
from contour_tracking.diagrams.loop import (
    add_actuation,
    add_measured_state,
    add_sensor_rate,
    measured_logs,
)
from contour_tracking.diagrams.scenario import (
    AnalyticPlant,
    NoFriction,
    Scenario,
    UrdfPlant,
)
from contour_tracking.diagrams.stiffness import time_constants
from contour_tracking.diagrams.validation import MIN_MAX_STEP
from contour_tracking.systems.analytic_arm import AnalyticScaraArm
from contour_tracking.systems.chattering import chattering_of_samples
from contour_tracking.systems.choices import APPROACH, CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.controller_contract import (
    ControllerContractError,
    check_controller,
    feeds_through,
)
from contour_tracking.systems.feedforward import NoFeedforward
from contour_tracking.systems.force_sensor import ForceSensor
from contour_tracking.systems.fuzzy_tuner import STATE_LAYOUT, FuzzyTunerParameters
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.kinematics import (
    inverse_kinematics,
    tool_tip_jacobian,
    tool_tip_position,
)
from contour_tracking.systems.planar_arm import (
    PlanarChain,
    UrdfArm,
    load_arm,
    motor_limits,
    start_pose,
)
from contour_tracking.systems.port_layout import with_named_ports
from contour_tracking.systems.references import ContactReferences
from contour_tracking.systems.scara_arm import AddScaraArm
from contour_tracking.systems.torque_replay import TorqueReplay
from contour_tracking.systems.wall_contact import WallContact, sensed_normal_force

# The log is taken at the controller's period (2 ms in the thesis), so that row k is the
# controller's sample k; logging faster would add integrator stops (periodic events cap
# the step), slower would lose samples.

# Divergence bounds: far outside anything the thesis arm does, well inside overflow.
MAX_JOINT_SPEED = 50.0  # rad/s
MAX_PENETRATION = 0.01  # m, 1 cm into a 1e5 N/m wall is 1 kN
CHECK_PERIOD = 0.5  # s of simulated time between divergence checks of the log


# The progress watchdog: a run whose simulated time advances by less than WATCH_FLOOR
# simulated seconds per wall-clock second over WATCH_TIME seconds of wall time is stopped
# as diverged (the thesis runs at ~25x real time, 2500x the floor). It is checked on a
# SIGALRM every WATCH_INTERVAL of wall time, which Drake's interruptible AdvanceTo
# delivers between steps: no Python call per step.
WATCH_FLOOR = 0.01  # simulated s per wall s
WATCH_TIME = 30.0  # s of wall time
WATCH_INTERVAL = 5.0  # s of wall time between checks


class _CrawlingError(Exception):
    """Raised from the watchdog's signal handler inside AdvanceTo."""


class _Watchdog:
    """SIGALRM every WATCH_INTERVAL while a run simulates, raising _CrawlingError once the
    last WATCH_TIME of wall time advanced the simulated time by less than WATCH_FLOOR
    times it. Off the main thread (a Dask worker's thread), where no signal reaches, it
    does nothing."""

    def __init__(self, context):
        self.context = context
        self.active = threading.current_thread() is threading.main_thread()

    def __enter__(self):
        if self.active:
            self.history = deque([(time.perf_counter(), self.context.get_time())])
            self.previous = signal.signal(signal.SIGALRM, self._check)
            signal.setitimer(signal.ITIMER_REAL, WATCH_INTERVAL, WATCH_INTERVAL)
        return self

    def _check(self, signum, frame) -> None:
        now, simulated = time.perf_counter(), self.context.get_time()
        self.history.append((now, simulated))
        while len(self.history) > 2 and now - self.history[1][0] >= WATCH_TIME:
            self.history.popleft()  # keep the newest sample at least WATCH_TIME old
        then, simulated_then = self.history[0]
        rate = (simulated - simulated_then) / (now - then)
        if now - then >= WATCH_TIME and rate < WATCH_FLOOR:
            raise _CrawlingError(
                f"{rate:.2g} simulated s per wall-clock s over the last {now - then:.3g} s, "
                f"below the floor of {WATCH_FLOOR:g}"
            )

    def __exit__(self, *exc) -> None:
        if self.active:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, self.previous)


def _stiffest(scenario) -> str:
    """The field of the fastest time constant (diagrams/stiffness.py), for the user."""
    fastest = time_constants(scenario, MIN_MAX_STEP)[0]
    return (
        f"the stiffest field is {fastest.path} = {fastest.value!r} (time constant "
        f"{fastest.formula}: {fastest.tau:.2g} s)"
    )


class DivergenceError(RuntimeError):
    """The simulation left the physical range; `time` is when, the message says how."""

    def __init__(self, message: str, time: float):
        super().__init__(message)
        self.time = time

    def __reduce__(self):  # so results cross process boundaries intact
        return (DivergenceError, (str(self), self.time))


@dataclass
class LoggedSignal:
    """Where one logged signal sits in the logger, and which sample a publish sees.

    The logger publishes at each sample instant t_k *before* the discrete updates there
    (Drake handles a step's publish events at its end, the next step's updates at its
    start). A signal of the continuous state, or computed for the sample about to be
    taken (constant gains), is seen at t_k: lag 0. A discrete state still holds sample
    k − 1 at t_k (the controller's τ, U_PID; the tuner's K): lag 1, its row k read from
    the publish at t_{k+1}. The tuner's Γ(k) is in its state only after its update at
    t_{k+1}: lag 2.
    """

    rows: slice
    lag: int


@dataclass
class BuiltDiagram:
    diagram: Diagram
    logger: VectorLogSink  # every logged signal, stacked
    layout: dict[str, LoggedSignal] = field(default_factory=dict)  # log name → rows, lag
    period: float = 0.002  # s, the log's (and the controller's) sampling period
    controller: dict = field(default_factory=dict)  # what ran (controller_provenance)

    @property
    def max_lag(self) -> int:
        """Publishes past a row needed to complete it: the run goes that many periods
        past its duration."""
        return max(signal.lag for signal in self.layout.values())


def _add_feedforward(builder: DiagramBuilder, scenario: Scenario, controller, signals: dict):
    """The feedforward-gains source on the controller's `feedforward_gains` port, its
    inputs connected by name from the controller's outputs (systems/choices.py); None
    for a controller without that input (the scenario must then say NoFeedforward)."""
    choice = scenario.feedforward
    entry = FEEDFORWARD.for_parameters(choice)
    takes_gains = controller.HasInputPort("feedforward_gains")
    if not takes_gains and isinstance(choice, NoFeedforward):
        return None
    if not takes_gains and not entry.adds_torque:
        raise ControllerContractError(
            f"controller {controller.get_name()}: no feedforward_gains input, but "
            f"feedforward is !{type(choice).__name__}; set feedforward=!NoFeedforward {{}}"
        )
    source = builder.AddNamedSystem("feedforward", with_named_ports(entry.factory(scenario)))
    for i in range(source.num_input_ports()):
        name = source.get_input_port(i).get_name()
        signal = signals[name] if name in signals else controller.GetOutputPort(name)
        builder.Connect(signal, source.get_input_port(i))
    if takes_gains:
        builder.Connect(source.get_output_port(0), controller.GetInputPort("feedforward_gains"))
    return source


def _motor_command(builder: DiagramBuilder, controller, feedforward):
    """The torque to the motors: the controller's command, plus the feedforward's
    `feedforward_torque` when it has one (a C++ Adder)."""
    command = controller.GetOutputPort("joint_torque_command")
    if feedforward is None or not feedforward.HasOutputPort("feedforward_torque"):
        return command
    total = builder.AddNamedSystem("command_plus_feedforward", Adder(2, command.size()))
    builder.Connect(command, total.get_input_port(0))
    builder.Connect(feedforward.GetOutputPort("feedforward_torque"), total.get_input_port(1))
    return total.get_output_port()


def _add_controller(builder: DiagramBuilder, scenario: Scenario, controller):
    """The controller, named "controller", held to the contract
    (systems/controller_contract.py): the scenario's registered choice
    (systems/choices.py), or `controller`, a System or a factory scenario → System; one
    with a stacked input (the built-in controllers) is shown with named ports
    (systems/port_layout.py)."""
    if controller is None:
        system = CONTROLLERS.for_parameters(scenario.controller).factory(scenario)
    elif isinstance(controller, System):
        system = controller
    elif callable(controller):
        system = controller(scenario)
    else:
        raise TypeError(
            f"controller must be a System or a factory scenario → System, got "
            f"{type(controller).__name__}"
        )
    system = with_named_ports(system)
    system.set_name("controller")
    check_controller(
        system,
        period=scenario.controller.period,
        tuned=isinstance(scenario.feedforward, FuzzyTunerParameters),
        joints=2 if not isinstance(scenario.arm, UrdfArm) else load_arm(scenario.arm).chain.n,
    )
    # A guarded approach wraps it (systems/guarded_approach.py); none returns it as is.
    wrapped = APPROACH.for_parameters(scenario.approach).factory(scenario, system)
    wrapped.set_name("controller")
    return builder.AddSystem(wrapped)


def _friction(scenario: Scenario) -> CoulombFrictionParameters | None:
    """The joints' Coulomb friction for the plant, None for NoFriction."""
    choice = scenario.friction
    if isinstance(choice, NoFriction):
        return None
    if isinstance(choice, CoulombFrictionParameters):
        return choice
    raise TypeError(f"friction: unsupported choice {type(choice).__name__}")


def _add_plant(builder: DiagramBuilder, scenario: Scenario):
    """The arm with its joint friction, named "arm": ports `actuation`,
    `applied_generalized_force`, `state` and a SetPositions(context, q) method, whichever
    the choice."""
    choice, friction = scenario.plant, _friction(scenario)
    if isinstance(scenario.arm, UrdfArm):  # any planar arm: its URDF's damping, no Coulomb
        plant = builder.AddSystem(MultibodyPlant(time_step=choice.time_step))
        plant.set_name("arm")
        load_arm(scenario.arm, plant)
        return plant
    if isinstance(choice, UrdfPlant):
        return AddScaraArm(
            builder, params=scenario.arm, time_step=choice.time_step, friction=friction
        )
    if isinstance(choice, AnalyticPlant):
        return builder.AddNamedSystem(
            "arm", AnalyticScaraArm(params=scenario.arm, friction=friction)
        )
    raise TypeError(f"plant: unsupported choice {type(choice).__name__}")


def _add_sensor(builder: DiagramBuilder, scenario: Scenario, contact_force):
    """The force sensor's reading of `contact_force`: the force itself when the sensor is
    ideal (no system in the loop), else a ForceSensor's output; held between the
    sensor's samples when it is slower (loop.force_sensor_period, diagrams/loop.py)."""
    if scenario.sensor.ideal:
        return add_sensor_rate(builder, scenario, contact_force)
    sensor = builder.AddNamedSystem(
        "sensor", ForceSensor(params=scenario.sensor, period=scenario.controller.period)
    )
    builder.Connect(contact_force, sensor.get_input_port())
    return add_sensor_rate(builder, scenario, sensor.get_output_port())


def _add_sensed_normal(builder: DiagramBuilder, scenario: Scenario, state, force_measured):
    """The sensor's reading projected on the contour's normal at the tip (the contract's
    normal_force_measured), computed in C++ from the arm state and the reading."""
    arm, chain = scenario.arm, arm_chain(scenario)
    both = builder.AddNamedSystem("state_and_sensor", Multiplexer([state.size(), 2]))
    builder.Connect(state, both.get_input_port(0))
    builder.Connect(force_measured, both.get_input_port(1))
    law = (
        sensed_normal_force(scenario.wall.geometry(), arm.l1, arm.l2)
        if chain is None
        else sensed_normal_force(scenario.wall.geometry(), chain=chain)
    )
    normal = builder.AddNamedSystem("sensed_normal_force", law)
    builder.Connect(both.get_output_port(), normal.get_input_port())
    return normal.get_output_port()


def _add_arm_and_wall(builder: DiagramBuilder, scenario: Scenario):
    """The arm (_add_plant) and the wall, named "wall", on the arm's state, its
    contact torque on the arm's applied_generalized_force; (plant, wall)."""
    plant, chain, arm = _add_plant(builder, scenario), arm_chain(scenario), scenario.arm
    wall = builder.AddNamedSystem(
        "wall",
        WallContact(l1=arm.l1, l2=arm.l2, params=scenario.wall)
        if chain is None
        else WallContact(params=scenario.wall, chain=chain),
    )
    builder.Connect(plant.GetOutputPort("state"), wall.GetInputPort("arm_state"))
    # The −J_Mᵀ F_e term of eq. 3.1.1, moved to the right-hand side.
    builder.Connect(
        wall.GetOutputPort("contact_joint_torque"), plant.GetInputPort("applied_generalized_force")
    )
    return plant, wall


def replay_torque(scenario: Scenario, t, tau, held: bool, starts: dict) -> dict[str, np.ndarray]:
    """The open loop of the output-error fit (docs/model.md §20.5): the scenario's arm,
    its wall and force sensor (with the scenario's noise: set noise_std = 0 for the
    model's output), driven by the torque samples τ [N·m] (N, n) at the times t [s]
    (TorqueReplay, held or linear), no controller. `starts`: row → (q, q̇, F_measured)
    at that row, each a segment's initial state (the sensor's lag, if any, starts at
    F_measured). Returns q (N, n) and F_measured (N, 2) at every row, NaN before the
    first start (a DivergenceError if the integrator gives up or crawls)."""
    t = np.asarray(t, dtype=float)
    builder = DiagramBuilder()
    plant, wall = _add_arm_and_wall(builder, scenario)
    period = float(np.median(np.diff(t)))
    source = builder.AddNamedSystem("torque", TorqueReplay(t, tau, period, held))
    builder.Connect(source.get_output_port(), plant.GetInputPort("actuation"))
    force_measured = _add_sensor(builder, scenario, wall.GetOutputPort("tool_tip_force"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    arm = plant.GetMyMutableContextFromRoot(context)
    lag = diagram.GetSubsystemByName("sensor") if scenario.sensor.time_constant > 0 else None
    lag = lag and lag.GetSubsystemByName("lag")
    hold = source.GetSubsystemByName("hold") if held else None
    force_context = force_measured.get_system().GetMyContextFromRoot(context)
    state = plant.GetOutputPort("state")
    q = np.full((t.size, state.size() // 2), np.nan)
    F = np.full((t.size, 2), np.nan)
    try:
        with _Watchdog(context):
            for k in range(min(starts), t.size):
                if k in starts:
                    q0, v0, F0 = starts[k]
                    context.SetTime(t[k])
                    plant.SetPositions(arm, q0)
                    plant.SetVelocities(arm, v0)
                    if lag is not None:
                        lag.GetMyMutableContextFromRoot(context).SetContinuousState(F0)
                    if hold is not None:
                        hold.GetMyMutableContextFromRoot(context).SetDiscreteState(tau[k])
                    simulator.Initialize()
                else:
                    simulator.AdvanceTo(t[k])
                q[k] = state.Eval(arm)[: q.shape[1]]
                F[k] = force_measured.Eval(force_context)
    except (_CrawlingError, RuntimeError) as error:
        at = context.get_time()
        raise DivergenceError(f"replay diverged at t = {at:.4f} s: {error}", at) from None
    return {"q": q, "F_measured": F}


def arm_chain(scenario: Scenario) -> PlanarChain | None:
    """The UrdfArm's kinematic chain; None for the SCARA (its closed form)."""
    return load_arm(scenario.arm).chain if isinstance(scenario.arm, UrdfArm) else None


def tip_positions(scenario: Scenario, q):
    """Tool-tip (x, y) [m] of joint positions q (n floats, or n arrays)."""
    chain = arm_chain(scenario)
    if chain is None:
        return tool_tip_position(q[0], q[1], scenario.arm.l1, scenario.arm.l2)
    return chain.tip_and_jacobian(list(q))[0]


def tip_positions_and_velocities(scenario: Scenario, q, v):
    """Tool-tip (x, y) [m] and (ẋ, ẏ) = J_M·q̇ [m/s] of joint positions and velocities
    (n floats, or n arrays each)."""
    chain = arm_chain(scenario)
    if chain is None:
        J = tool_tip_jacobian(q[0], q[1], scenario.arm.l1, scenario.arm.l2)
        position = tool_tip_position(q[0], q[1], scenario.arm.l1, scenario.arm.l2)
    else:
        position, J = chain.tip_and_jacobian(list(q))
    velocity = tuple(sum(row[i] * v[i] for i in range(len(v))) for row in J)
    return position, velocity


def start_positions(scenario: Scenario) -> tuple[float, ...]:
    """Joint angles [rad] of the start pose."""
    arm, start = scenario.arm, scenario.start
    if isinstance(arm, UrdfArm):
        return tuple(start_pose(arm, arm_chain(scenario), start.tip, start.elbow_sign))
    return inverse_kinematics(start.tip[0], start.tip[1], arm.l1, arm.l2, start.elbow_sign)


def build_diagram(scenario: Scenario, controller=None) -> BuiltDiagram:
    """The closed loop of `scenario`. `controller` replaces the scenario's controller:
    a System, or a factory called with the scenario, that keeps the contract of
    systems/controller_contract.py."""
    builder = DiagramBuilder()
    plant, wall = _add_arm_and_wall(builder, scenario)
    surface = scenario.wall.geometry()
    state = plant.GetOutputPort("state")

    x0, y0 = tip_positions(scenario, start_positions(scenario))
    references = builder.AddNamedSystem(
        "references",
        ContactReferences(
            params=scenario.references,
            start_tangential_position=surface.frame(x0, y0).s,
            until=scenario.duration + 1.0,  # a sine's knots cover the run and its last lags
        ),
    )
    ran = controller_provenance(scenario, controller)
    controller = _add_controller(builder, scenario, controller)
    force_measured = _add_sensor(builder, scenario, wall.GetOutputPort("tool_tip_force"))
    # What the controller reads of the arm: its encoders and velocity estimate (loop).
    measured = add_measured_state(builder, scenario, state, start_positions(scenario))
    sources = {
        "arm_state": measured,
        "force_measured": force_measured,
        "references": references.GetOutputPort("references"),
    }
    if controller.HasInputPort("normal_force_measured"):
        sources["normal_force_measured"] = _add_sensed_normal(
            builder, scenario, measured, force_measured
        )
    for name, source in sources.items():
        if controller.HasInputPort(name):
            builder.Connect(source, controller.GetInputPort(name))
    feedforward = _add_feedforward(builder, scenario, controller, sources)
    command = _motor_command(builder, controller, feedforward)
    applied, applied_lag = add_actuation(
        builder, scenario, command, feeds_through(controller, "joint_torque_command")
    )
    builder.Connect(applied, plant.GetInputPort("actuation"))

    logged = {  # name: (port, lag), see LoggedSignal
        "arm_state": (state, 0),
        "F_N": (wall.GetOutputPort("normal_contact_force"), 0),  # the true F_N
        # The sensor's reading at t_k: its noise is the sample's, drawn at t_{k−1}.
        "force_measured": (force_measured, 0),
        "references": (references.GetOutputPort("references"), 0),  # ref_n, ref_t, s_ref
    }
    if measured is not state:  # the encoders' angles and the q̇ estimate at t_k
        logged["measured_state"] = (measured, 0)
    if applied_lag is not None:  # the delayed (held) or lagged (continuous) torque
        logged["tau_applied"] = (applied, applied_lag)
    # The controller's outputs: held state shows the previous sample at t_k (lag 1),
    # a direct-feedthrough output the present one (lag 0).
    for name, port_name in (
        ("tau_cmd", "joint_torque_command"),
        ("u_pid", "u_pid"),
        ("tracking_errors", "tracking_errors"),
    ):
        if controller.HasOutputPort(port_name):
            lag = 0 if feeds_through(controller, port_name) else 1
            logged[name] = (controller.GetOutputPort(port_name), lag)
    if controller.HasOutputPort("approach_state"):  # the supervisor's, held: lag 1
        logged["approach_state"] = (controller.GetOutputPort("approach_state"), 1)
    if controller.HasOutputPort("task_frame"):  # (n̂_x, n̂_y, θ, ŝ) of the latest sample
        logged["task_frame"] = (controller.GetOutputPort("task_frame"), 1)
    if feedforward is not None and feedforward.HasOutputPort("feedforward_torque"):
        logged["tau_ff"] = (feedforward.GetOutputPort("feedforward_torque"), 1)  # held state
    if feedforward is not None and feedforward.HasOutputPort("tuner_state"):
        # The tuner's state after its update at sample k holds Γ(k−1) and K(k): K(k) is
        # read a publish later (lag 1), Γ(k) two (lag 2). A state output is read in C++;
        # its feedthrough outputs would cost two Python calls a sample.
        logged["tuner_state"] = (feedforward.GetOutputPort("tuner_state"), 0)
    elif feedforward is not None and controller.HasInputPort("feedforward_gains"):
        logged["gains"] = (feedforward.get_output_port(0), 0)  # [k_V, k_F] of sample k
    # One logger of all the logged signals side by side: one publish event per sample
    # instead of one per signal (eight loggers cost ~6 % more of a thesis run), and a
    # run stopped mid-publish cannot leave the signals' logs different lengths.
    sizes = [port.size() for port, _ in logged.values()]
    bundle = builder.AddNamedSystem("logged_signals", Multiplexer(sizes))
    layout, row = {}, 0
    for i, (name, (port, lag)) in enumerate(logged.items()):
        builder.Connect(port, bundle.get_input_port(i))
        layout[name] = LoggedSignal(slice(row, row + sizes[i]), lag)
        row += sizes[i]
    if "tuner_state" in layout:
        start = layout.pop("tuner_state").rows.start
        for name, entry, lag in (("gains", "feedforward_gains", 1), ("gamma", "chattering", 2)):
            rows = STATE_LAYOUT.slice(entry)
            layout[name] = LoggedSignal(slice(start + rows.start, start + rows.stop), lag)
    period = scenario.controller.period
    logger = LogVectorOutput(bundle.get_output_port(), builder, period)
    logger.set_name("log")
    diagram = builder.Build()
    diagram.set_name("contour_tracking")
    return BuiltDiagram(
        diagram=diagram, logger=logger, layout=layout, period=period, controller=ran
    )


def controller_provenance(scenario: Scenario, controller=None) -> dict:
    """What runs as the controller: the scenario's registered choice (its registry name
    and `module:Class`), or a user's System or factory given to build_diagram, which the
    run folder's scenario.yaml cannot rebuild."""
    if controller is None:
        choice = CONTROLLERS.for_parameters(scenario.controller)
        return {"name": choice.name, "source": choice.source, "rebuildable": True}
    kind = type(controller) if isinstance(controller, System) else controller
    name = f"{kind.__module__}:{getattr(kind, '__qualname__', type(kind).__name__)}"
    return {"name": name, "source": name, "rebuildable": False}


def _first_violation(states: np.ndarray, surface, scenario) -> tuple[int, str] | None:
    """(index, cause) of the first logged arm state (columns q1, q2, q̇1, q̇2) outside
    the physical range, or None. Vectorised: it runs on each new stretch of the log."""
    n = states.shape[0] // 2
    speed = np.max(np.abs(states[n:]), axis=0)
    x, y = tip_positions(scenario, list(states[:n]))
    with np.errstate(invalid="ignore", divide="ignore"):  # a non-finite state: below
        depth = np.nan_to_num(surface.frame(x, y).penetration)
    checks = [
        (~np.all(np.isfinite(states), axis=0), lambda i: "non-finite arm state"),
        (
            speed > MAX_JOINT_SPEED,
            lambda i: f"joint speed {speed[i]:.3g} rad/s > {MAX_JOINT_SPEED}",
        ),
        (
            depth > MAX_PENETRATION,
            lambda i: f"wall penetration {depth[i]:.3g} m > {MAX_PENETRATION} m",
        ),
    ]
    found = [(int(np.argmax(bad)), cause) for bad, cause in checks if bad.any()]
    if not found:
        return None
    index, cause = min(found, key=lambda f: f[0])
    return index, cause(index)


def _logs_as_arrays(built: BuiltDiagram, context, scenario: Scenario) -> dict[str, np.ndarray]:
    """Row k of every log is sample k at t_k: the measurements at t_k and the controller's
    sample-k quantities (see LoggedSignal); the last max_lag publishes only complete
    the rows before them."""
    log = built.logger.FindLog(context)
    t, data = log.sample_times(), log.data()
    rows = max(t.size - built.max_lag, 0)
    column = {
        name: data[signal.rows, signal.lag : signal.lag + rows]
        for name, signal in built.layout.items()
    }
    n = column["arm_state"].shape[0] // 2
    q = column["arm_state"][:n].T
    (x, y), (vx, vy) = tip_positions_and_velocities(scenario, list(q.T), column["arm_state"][n:])
    tip_frame = scenario.wall.geometry().frame(x, y)
    s = tip_frame.s  # arc length of the closest contour point
    nx, ny = tip_frame.normal
    tau_cmd = column["tau_cmd"].T
    arm = scenario.arm
    # What the motors apply: the command clamped at their capacities (the URDF's effort
    # limits, which the plant always applies; tests/test_swaps.py checks it against the
    # MultibodyPlant's net actuation).
    limits = motor_limits(arm)
    # What reaches the motors: the command (+ the feedforward's torque), or with a
    # computation delay or an actuator (loop) the delayed, lagged command.
    if "tau_applied" in column:
        reaching = column["tau_applied"].T
    else:
        reaching = tau_cmd + column["tau_ff"].T if "tau_ff" in column else tau_cmd
    tau = np.clip(reaching, np.negative(limits), limits)
    logs = {
        "t": t[:rows],
        "q": q,
        "x": x,
        "y": y,
        "s": s,
        "s_ref": column["references"][2],
        "F_N": column["F_N"][0],
        "F_measured": column["force_measured"].T,
        "F_ref": column["references"][0],
        "tau_cmd": tau_cmd,
        "tau": tau,
        # Tangential position error along the contour, s_ref − s (on the thesis wall s = y).
        "e_s": column["references"][2] - s,
        # ṗ·n, the tip's speed along the contour's outward normal (< 0 towards the wall).
        "v_n": vx * nx + vy * ny,
        # Γ of the applied torques (eq. 4.1, thesis figures 4.6-4.7).
        "gamma_tau": chattering_of_samples(tau),
    }
    if "tau_ff" in column:
        logs["tau_ff"] = column["tau_ff"].T
    measured_logs(column, logs)
    if "u_pid" in column:
        logs["u_pid"] = column["u_pid"].T
    if "tracking_errors" in column:
        logs["e_V"] = column["tracking_errors"][0]
    if "gains" in column:
        logs["k_V"], logs["k_F"] = column["gains"]
    if "gamma" in column:
        logs["gamma"] = column["gamma"].T
    if "approach_state" in column:  # STATE's phase (0 approach, 1 contact) and w
        logs["phase"] = column["approach_state"][0]
        logs["handover"] = column["approach_state"][1]
    if "task_frame" in column:  # the estimated normal against the contour's at the tip
        n_hat = column["task_frame"][:2].T
        logs["n_hat"] = n_hat
        true_x, true_y = scenario.wall.geometry().frame(x, y).normal
        cross = n_hat[:, 0] * true_y - n_hat[:, 1] * true_x
        dot = n_hat[:, 0] * true_x + n_hat[:, 1] * true_y
        logs["normal_angle_error"] = np.degrees(np.arctan2(cross, dot))
    return check_logs(logs)


@dataclass
class SimulationResult:
    logs: dict[str, np.ndarray]
    wall_time: float  # s, simulation only (after the diagram is built)
    torque_limits: tuple[float, float]  # N·m, the arm's motor capacities (base, elbow)
    steps: int = 0  # integrator steps taken
    derivative_evaluations: int = 0  # evaluations of the diagram's time derivatives
    diverged: DivergenceError | None = None  # set when the run stopped early
    controller: dict = field(default_factory=dict)  # what ran (controller_provenance)
    interrupted: bool = False  # stopped by Ctrl-C: the logs end where it stopped

    @property
    def complete(self) -> bool:
        return self.diverged is None and not self.interrupted


class SimulationInterrupted(KeyboardInterrupt):
    """Ctrl-C during a simulation; `result` holds the logs up to that moment."""

    def __init__(self, result: SimulationResult):
        super().__init__(f"interrupted at t = {result.logs['t'][-1]:.4f} s")
        self.result = result
        self.written = None  # the folder, once a caller has written the logs there


def simulate(
    scenario: Scenario, built: BuiltDiagram | None = None, progress=None
) -> SimulationResult:
    """Runs the scenario (on `built`, its diagram, when given); returns the logs, one row
    per controller sample from t = 0 to the duration. `progress`, when given, is called
    with the simulated time [s] every CHECK_PERIOD of it (the CLI's progress line).

    The simulation runs max_lag periods (1, or 2 with the fuzzy tuner) past the duration:
    the publishes there complete the last rows (LoggedSignal).

    A diverging run stops within CHECK_PERIOD of the first logged state outside the
    physical range (non-finite, joint speed or penetration beyond the bounds above),
    which dates the divergence, or when the integrator gives up; its logs up to then are
    returned with `diverged` set. Ctrl-C raises SimulationInterrupted, which carries the
    logs up to that moment.
    """
    built = built or build_diagram(scenario)
    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    if scenario.sensor.noise_std > 0.0:  # the sensor's noise, from the scenario's seed
        built.diagram.SetRandomContext(context, RandomGenerator(scenario.sensor.seed))
    plant = built.diagram.GetSubsystemByName("arm")
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), start_positions(scenario))
    surface = scenario.wall.geometry()
    log, state_rows = built.logger.FindLog(context), built.layout["arm_state"].rows
    diverged, interrupted = None, False
    start = time.perf_counter()
    try:
        # Every CHECK_PERIOD of simulated time the new stretch of the 2 ms state log is
        # checked, rather than every integrator step with a per-step monitor (a Python
        # call per step, ~10 % of the run time). data() copies the whole log, so checking
        # every 0.05 s cost another ~4 %; every 0.5 s costs nothing measurable.
        end = scenario.duration + built.max_lag * built.period
        checked, chunks = 0, math.ceil(round(end / CHECK_PERIOD, 9))
        with _Watchdog(context):
            for k in range(1, chunks + 1):
                simulator.AdvanceTo(min(end, k * CHECK_PERIOD))
                states = log.data()[state_rows, checked:]
                violation = _first_violation(states, surface, scenario)
                if violation is not None:
                    index, cause = violation
                    t = float(log.sample_times()[checked + index])
                    diverged = DivergenceError(f"simulation diverged at t = {t:.4f} s: {cause}", t)
                    break
                checked = log.num_samples()
                if progress is not None:
                    progress(context.get_time())
    except _CrawlingError as crawling:
        t = context.get_time()
        message = f"simulation too slow at t = {t:.4f} s: {crawling}; {_stiffest(scenario)}"
        diverged = DivergenceError(message, t)
    except RuntimeError as error:  # the integrator giving up on an exploding state
        t = context.get_time()
        diverged = DivergenceError(f"simulation diverged at t = {t:.4f} s: {error}", t)
    except KeyboardInterrupt:
        interrupted = True
    wall_time = time.perf_counter() - start
    integrator = simulator.get_integrator()
    result = SimulationResult(
        logs=_logs_as_arrays(built, context, scenario),
        wall_time=wall_time,
        steps=integrator.get_num_steps_taken(),
        derivative_evaluations=integrator.get_num_derivative_evaluations(),
        diverged=diverged,
        interrupted=interrupted,
        controller=built.controller,
        torque_limits=tuple(motor_limits(scenario.arm)),
    )
    if interrupted:
        raise SimulationInterrupted(result) from None
    return result
