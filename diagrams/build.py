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
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import LogVectorOutput, Multiplexer, VectorLogSink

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
from contour_tracking.systems.analytic_arm import AnalyticScaraArm
from contour_tracking.systems.chattering import chattering_of_samples
from contour_tracking.systems.choices import CONTROLLERS, FEEDFORWARD
from contour_tracking.systems.controller_contract import (
    ControllerContractError,
    check_controller,
    feeds_through,
)
from contour_tracking.systems.feedforward import NoFeedforward
from contour_tracking.systems.force_sensor import ForceSensor
from contour_tracking.systems.fuzzy_tuner import FuzzyTunerParameters
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.kinematics import inverse_kinematics, tool_tip_position
from contour_tracking.systems.port_layout import with_named_ports
from contour_tracking.systems.references import ContactReferences
from contour_tracking.systems.scara_arm import AddScaraArm
from contour_tracking.systems.wall_contact import WallContact, sensed_normal_force

# The log is taken at the controller's period (2 ms in the thesis), so that row k is the
# controller's sample k; logging faster would add integrator stops (periodic events cap
# the step), slower would lose samples.

# Divergence bounds: far outside anything the thesis arm does, well inside overflow.
MAX_JOINT_SPEED = 50.0  # rad/s
MAX_PENETRATION = 0.01  # m, 1 cm into a 1e5 N/m wall is 1 kN
CHECK_PERIOD = 0.5  # s of simulated time between divergence checks of the log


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

    @property
    def max_lag(self) -> int:
        """Publishes past a row needed to complete it: the run goes that many periods
        past its duration."""
        return max(signal.lag for signal in self.layout.values())


def _add_feedforward(builder: DiagramBuilder, scenario: Scenario, controller):
    """The feedforward-gains source on the controller's `feedforward_gains` port, its
    inputs connected by name from the controller's outputs (systems/choices.py); None
    for a controller without that input (the scenario must then say NoFeedforward)."""
    choice = scenario.feedforward
    if not controller.HasInputPort("feedforward_gains"):
        if not isinstance(choice, NoFeedforward):
            raise ControllerContractError(
                f"controller {controller.get_name()}: no feedforward_gains input, but "
                f"feedforward is !{type(choice).__name__}; set feedforward=!NoFeedforward {{}}"
            )
        return None
    source = builder.AddNamedSystem(
        "feedforward", with_named_ports(FEEDFORWARD.for_parameters(choice).factory(scenario))
    )
    for i in range(source.num_input_ports()):
        name = source.get_input_port(i).get_name()
        builder.Connect(controller.GetOutputPort(name), source.get_input_port(i))
    builder.Connect(source.get_output_port(0), controller.GetInputPort("feedforward_gains"))
    return source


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
    )
    return builder.AddSystem(system)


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
    arm = scenario.arm
    both = builder.AddNamedSystem("state_and_sensor", Multiplexer([4, 2]))
    builder.Connect(state, both.get_input_port(0))
    builder.Connect(force_measured, both.get_input_port(1))
    normal = builder.AddNamedSystem(
        "sensed_normal_force", sensed_normal_force(scenario.wall.geometry(), arm.l1, arm.l2)
    )
    builder.Connect(both.get_output_port(), normal.get_input_port())
    return normal.get_output_port()


def start_positions(scenario: Scenario) -> tuple[float, float]:
    """Joint angles [rad] of the start pose."""
    arm, start = scenario.arm, scenario.start
    return inverse_kinematics(start.tip[0], start.tip[1], arm.l1, arm.l2, start.elbow_sign)


def build_diagram(scenario: Scenario, controller=None) -> BuiltDiagram:
    """The closed loop of `scenario`. `controller` replaces the scenario's controller:
    a System, or a factory called with the scenario, that keeps the contract of
    systems/controller_contract.py."""
    builder = DiagramBuilder()
    arm = scenario.arm
    plant = _add_plant(builder, scenario)
    surface = scenario.wall.geometry()
    wall = builder.AddNamedSystem("wall", WallContact(l1=arm.l1, l2=arm.l2, params=scenario.wall))
    state = plant.GetOutputPort("state")
    builder.Connect(state, wall.GetInputPort("arm_state"))
    # The −J_Mᵀ F_e term of eq. 3.1.1, moved to the right-hand side.
    builder.Connect(
        wall.GetOutputPort("contact_joint_torque"), plant.GetInputPort("applied_generalized_force")
    )

    x0, y0 = tool_tip_position(*start_positions(scenario), arm.l1, arm.l2)
    references = builder.AddNamedSystem(
        "references",
        ContactReferences(
            params=scenario.references,
            start_tangential_position=surface.frame(x0, y0).s,
            until=scenario.duration + 1.0,  # a sine's knots cover the run and its last lags
        ),
    )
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
    torque = controller.GetOutputPort("joint_torque_command")
    applied, applied_lag = add_actuation(
        builder, scenario, torque, feeds_through(controller, "joint_torque_command")
    )
    builder.Connect(applied, plant.GetInputPort("actuation"))
    feedforward = _add_feedforward(builder, scenario, controller)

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
    if controller.HasOutputPort("task_frame"):  # (n̂_x, n̂_y, θ, ŝ) of the latest sample
        logged["task_frame"] = (controller.GetOutputPort("task_frame"), 1)
    if feedforward is not None and feedforward.HasOutputPort("tuner_state"):
        # The tuner's state after its update at sample k holds Γ(k−1) and K(k): K(k) is
        # read a publish later (lag 1), Γ(k) two (lag 2). A state output is read in C++;
        # its feedthrough outputs would cost two Python calls a sample.
        logged["tuner_state"] = (feedforward.GetOutputPort("tuner_state"), 0)
    elif feedforward is not None:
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
        start = layout.pop("tuner_state").rows.start  # [Γ1, Γ2, k_V, k_F, ...]
        layout["gains"] = LoggedSignal(slice(start + 2, start + 4), 1)
        layout["gamma"] = LoggedSignal(slice(start, start + 2), 2)
    period = scenario.controller.period
    logger = LogVectorOutput(bundle.get_output_port(), builder, period)
    logger.set_name("log")
    diagram = builder.Build()
    diagram.set_name("contour_tracking")
    return BuiltDiagram(diagram=diagram, logger=logger, layout=layout, period=period)


def _first_violation(states: np.ndarray, surface, arm) -> tuple[int, str] | None:
    """(index, cause) of the first logged arm state (columns q1, q2, q̇1, q̇2) outside
    the physical range, or None. Vectorised: it runs on each new stretch of the log."""
    q1, q2, v1, v2 = states
    speed = np.maximum(np.abs(v1), np.abs(v2))
    x, y = tool_tip_position(q1, q2, arm.l1, arm.l2)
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
    q = column["arm_state"][:2].T
    x, y = tool_tip_position(q[:, 0], q[:, 1], scenario.arm.l1, scenario.arm.l2)
    s = scenario.wall.geometry().frame(x, y).s  # arc length of the closest contour point
    tau_cmd = column["tau_cmd"].T
    arm = scenario.arm
    # What the motors apply: the command clamped at their capacities (the URDF's effort
    # limits, which the plant always applies; tests/test_swaps.py checks it against the
    # MultibodyPlant's net actuation).
    # With a computation delay or an actuator (loop), what reaches the motors instead.
    reaching = column["tau_applied"].T if "tau_applied" in column else tau_cmd
    tau = np.clip(reaching, [-arm.tau1_max, -arm.tau2_max], [arm.tau1_max, arm.tau2_max])
    logs = {
        "t": t[:rows],
        "q": q,
        "x": x,
        "y": y,
        "y_ref": column["references"][2],
        "F_N": column["F_N"][0],
        "F_measured": column["force_measured"].T,
        "F_ref": column["references"][0],
        "tau_cmd": tau_cmd,
        "tau": tau,
        # Tangential position error along the contour, s_ref − s (y_ref − y on the thesis wall).
        "e_s": column["references"][2] - s,
        # Γ of the applied torques (eq. 4.1, thesis figures 4.6-4.7).
        "gamma_tau": chattering_of_samples(tau),
    }
    measured_logs(column, logs)
    if "u_pid" in column:
        logs["u_pid"] = column["u_pid"].T
    if "tracking_errors" in column:
        logs["e_V"] = column["tracking_errors"][0]
    if "gains" in column:
        logs["k_V"], logs["k_F"] = column["gains"]
    if "gamma" in column:
        logs["gamma"] = column["gamma"].T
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
        for k in range(1, chunks + 1):
            simulator.AdvanceTo(min(end, k * CHECK_PERIOD))
            violation = _first_violation(log.data()[state_rows, checked:], surface, scenario.arm)
            if violation is not None:
                index, cause = violation
                t = float(log.sample_times()[checked + index])
                diverged = DivergenceError(f"simulation diverged at t = {t:.4f} s: {cause}", t)
                break
            checked = log.num_samples()
            if progress is not None:
                progress(context.get_time())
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
        torque_limits=(scenario.arm.tau1_max, scenario.arm.tau2_max),
    )
    if interrupted:
        raise SimulationInterrupted(result) from None
    return result
