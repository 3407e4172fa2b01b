"""Linearisation of the whole sampled loop over one controller period (docs/model.md §19).

The state x is the diagram's continuous state (the arm) followed by every discrete state
group (controller, filters, sensor, tuner) in the diagram's order. At a sample instant
t_k the context holds x_k with the sample at t_k still to be taken (what a Simulator's
AdvanceTo(t_k) leaves, and what a fresh Initialize at t_k keeps pending); the map
x_{k+1} = Φ(x_k) is one AdvanceTo(t_k + T) from there: the one discrete update at t_k,
then the plant integrated under the held command. The integration is fixed-step
(SUBSTEPS steps of an explicit Runge-Kutta scheme a period), so Φ is a smooth function
of x and finite differences see no step-size control.

The Jacobian ∂Φ/∂x is taken by central differences (any system: the Python controllers
and user plug-ins too), with the step of state i h_i = FD_RELATIVE · max(|x_i|, FD_FLOOR),
or by AutoDiff when every system converts (`diagram.ToAutoDiffXd()`; the Python
LeafSystems do not). States under a `frozen` path (the fuzzy tuner's gains) are held at
their operating values and left out of x.
"""

import cmath
import math
from dataclasses import dataclass, replace

import numpy as np
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator, Simulator_
from pydrake.systems.framework import Diagram
from pydrake.systems.primitives import DiscreteTimeDelay

SUBSTEPS = 100  # fixed integration steps per controller period in Φ
SCHEME = "runge_kutta3"  # explicit; T/100 keeps the friction's stick slope inside its region
FD_RELATIVE = 1e-6  # central-difference step relative to the state's magnitude
FD_FLOOR = 1e-2  # magnitude below which the step stays FD_RELATIVE · FD_FLOOR
FD_COARSE = 10.0  # the second Jacobian's steps, relative to fd_steps: the FD error
FD_ROUNDING = 1e-7  # least FD error of an eigenvalue: the spread measured across steps
# 1e-8 … 1e-4 on a mode of a continuum of rest points (z = 1 exactly), docs/model.md §19
DEADBEAT = 1e-12  # |z| below this: a state forgotten in one period (no frequency)


@dataclass(frozen=True)
class StateEntry:
    name: str  # e.g. "arm.q1", "controller.memory[0]"
    kind: str  # "continuous" or "discrete"
    group: int  # the diagram's discrete group (-1 for continuous)
    index: int  # within the continuous vector or the group


def _leaf_names(system, size: int) -> list[str]:
    layout = getattr(system, "state_layout", None)
    if layout is not None and layout.size == size:
        return layout.element_names()
    if size == 4 and system.num_continuous_states() == 4:
        return ["q1", "q2", "v1", "v2"]  # the arm's (q, q̇)
    if hasattr(system, "GetStateNames"):  # a MultibodyPlant
        names = list(system.GetStateNames(False))
        if len(names) == size:
            return names
    return [f"x[{i}]" for i in range(size)]


def _path(system) -> str:
    """The system's path below the root diagram, joined by '.'."""
    return ".".join(p for p in system.GetSystemPathname().split("::")[2:] if p)


def _leaves(diagram: Diagram):
    for system in diagram.GetSystems():
        if isinstance(system, Diagram):
            yield from _leaves(system)
        else:
            yield system


def state_entries(diagram: Diagram) -> list[StateEntry]:
    """Every state the diagram holds, named by subsystem path: the continuous vector in
    the diagram's order, then each discrete group."""
    continuous, discrete = [], []
    for leaf in _leaves(diagram):
        n = leaf.num_continuous_states()
        if n:
            for name in _leaf_names(leaf, n):
                continuous.append(f"{_path(leaf)}.{name}")
        for g in range(leaf.num_discrete_state_groups()):
            size = leaf.CreateDefaultContext().get_discrete_state(g).size()
            names = _leaf_names(leaf, size)
            prefix = _path(leaf) if leaf.num_discrete_state_groups() == 1 else f"{_path(leaf)}#{g}"
            discrete.append([f"{prefix}.{name}" for name in names])
    if len(continuous) != diagram.num_continuous_states():
        raise RuntimeError("the continuous state's names do not add up to the diagram's")
    entries = [StateEntry(n, "continuous", -1, i) for i, n in enumerate(continuous)]
    for g, names in enumerate(discrete):
        entries += [StateEntry(n, "discrete", g, i) for i, n in enumerate(names)]
    return entries


def get_state(context) -> np.ndarray:
    """x: continuous state, then every discrete group, as one vector."""
    parts = [context.get_continuous_state_vector().CopyToVector()]
    state = context.get_discrete_state()
    parts += [state.get_vector(g).CopyToVector() for g in range(state.num_groups())]
    return np.concatenate(parts)


def set_state(context, x) -> None:
    n = context.num_continuous_states()
    context.SetContinuousState(x[:n])
    state = context.get_mutable_discrete_state()
    for g in range(state.num_groups()):
        size = state.get_vector(g).size()
        state.get_mutable_vector(g).SetFromVector(x[n : n + size])
        n += size


class PeriodMap:
    """Φ over the states not frozen: x_free(t_k) → x_free(t_k + T), every other state
    taken from `context` (its time t_k, parameters and frozen states)."""

    def __init__(self, diagram: Diagram, context, period: float, frozen: tuple[str, ...] = ()):
        self.diagram, self.period = diagram, period
        self.entries = state_entries(diagram)
        self.free = np.array([not e.name.startswith(frozen) for e in self.entries], dtype=bool)
        self.names = [e.name for e, f in zip(self.entries, self.free, strict=True) if f]
        self.base = context.Clone()
        self.x_all = get_state(context)
        self.x0 = self.x_all[self.free]
        self.simulator = Simulator(diagram, diagram.CreateDefaultContext())
        ResetIntegratorFromFlags(self.simulator, SCHEME, period / SUBSTEPS)
        self.simulator.get_mutable_integrator().set_fixed_step_mode(True)
        self.end_context = None  # the context after the latest evaluation

    def __call__(self, x_free) -> np.ndarray:
        context = self.simulator.get_mutable_context()
        context.SetTimeStateAndParametersFrom(self.base)
        x = self.x_all.copy()
        x[self.free] = x_free
        set_state(context, x)
        self.simulator.Initialize()  # the sample at t_k is pending: one update a period
        self.simulator.AdvanceTo(self.base.get_time() + self.period)
        self.end_context = context
        return get_state(context)[self.free]


def fd_steps(x) -> np.ndarray:
    """h_i = FD_RELATIVE · max(|x_i|, FD_FLOOR)."""
    return FD_RELATIVE * np.maximum(np.abs(x), FD_FLOOR)


def fd_jacobian(phi, x0, check=None, scale: float = 1.0) -> np.ndarray:
    """∂Φ/∂x by central differences with scale · fd_steps(x0); `check`, when given, is
    called after every evaluation (e.g. to see the contact stays active)."""
    x0 = np.asarray(x0, dtype=float)
    steps = scale * fd_steps(x0)
    J = np.empty((x0.size, x0.size))
    for i, h in enumerate(steps):
        plus, minus = x0.copy(), x0.copy()
        plus[i] += h
        minus[i] -= h
        f_plus = phi(plus)
        if check is not None:
            check()
        f_minus = phi(minus)
        if check is not None:
            check()
        J[:, i] = (f_plus - f_minus) / (2.0 * h)
    return J


def autodiff_jacobian(period_map: PeriodMap) -> np.ndarray:
    """∂Φ/∂x by AutoDiff through the same fixed-step simulation; raises RuntimeError
    when a system does not convert to AutoDiffXd (the Python LeafSystems)."""
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, InitializeAutoDiff

    diagram = period_map.diagram.ToAutoDiffXd()
    simulator = Simulator_[AutoDiffXd](diagram)
    ResetIntegratorFromFlags(simulator, SCHEME, period_map.period / SUBSTEPS)
    simulator.get_mutable_integrator().set_fixed_step_mode(True)
    context = simulator.get_mutable_context()
    context.SetTime(period_map.base.get_time())
    free = period_map.free
    seeded = InitializeAutoDiff(period_map.x0).ravel()
    x = np.array([AutoDiffXd(v) for v in period_map.x_all], dtype=object)
    x[free] = seeded
    set_state(context, x)
    simulator.Initialize()
    simulator.AdvanceTo(period_map.base.get_time() + period_map.period)
    return ExtractGradient(get_state(context)[free])


def jacobian(period_map: PeriodMap, method: str = "auto", check=None) -> tuple[np.ndarray, str]:
    """(J, the method used): "autodiff", "fd", or "auto": AutoDiff when every system
    converts, else finite differences."""
    if method in ("auto", "autodiff"):
        try:
            return autodiff_jacobian(period_map), "autodiff"
        except RuntimeError:
            if method == "autodiff":
                raise
    return fd_jacobian(period_map, period_map.x0, check), "fd"


@dataclass
class Mode:
    z: complex  # eigenvalue of ∂Φ/∂x
    frequency: float | None  # Hz, |Im s| / 2π of s = ln z / T (None: deadbeat)
    damping: float | None  # ζ = −Re s / |s| (None: deadbeat)
    error: float = 0.0  # |z − z'|, z' the nearest eigenvalue of the Jacobian by 10× steps

    def as_dict(self) -> dict:
        return {
            "re": self.z.real,
            "im": self.z.imag,
            "abs": abs(self.z),
            "frequency [Hz]": self.frequency,
            "damping_ratio": self.damping,
            "fd_error": self.error,
        }


def mode_of(z: complex, period: float) -> Mode:
    """z = exp(sT): s = ln z / T on the principal branch (|Im s| ≤ π/T, Nyquist)."""
    if abs(z) < DEADBEAT:
        return Mode(complex(z), None, None)
    s = cmath.log(z) / period
    return Mode(complex(z), abs(s.imag) / (2.0 * math.pi), -s.real / abs(s) if s else 0.0)


def modes(J: np.ndarray, period: float) -> tuple[list[Mode], np.ndarray]:
    """The eigenvalues as Modes, largest |z| first, and their eigenvectors (columns)."""
    z, vectors = np.linalg.eig(J)
    order = np.argsort(-np.abs(z), kind="stable")
    return [mode_of(complex(v), period) for v in z[order]], vectors[:, order]


def with_errors(found: list[Mode], coarse: np.ndarray) -> list[Mode]:
    """Each mode with its finite-difference error: the distance to the nearest
    eigenvalue of `coarse`, the Jacobian by FD_COARSE times the steps. Central
    differences err by O(h²) (truncation) plus O(ε_machine/h) (rounding); the step
    10× larger moves an eigenvalue by about its own truncation error, and the measured
    spread (docs/model.md §19) bounds the rounding at FD_RELATIVE."""
    others = np.linalg.eigvals(coarse)
    return [replace(m, error=max(float(np.min(np.abs(others - m.z))), FD_ROUNDING)) for m in found]


def on_the_circle(found: list[Mode]) -> list[Mode]:
    """The modes whose |z| is within its FD error of 1: their side of the unit circle
    is below what the finite differences resolve."""
    return [m for m in found if abs(abs(m.z) - 1.0) <= m.error]


def clearly_outside(found: list[Mode]) -> list[Mode]:
    """The modes whose |z| − 1 exceeds its FD error: outside the unit circle whatever
    the finite differences' error."""
    return [m for m in found if abs(m.z) - 1.0 > m.error]


def verdict_of(found: list[Mode]) -> str:
    """The verdict rule (docs/model.md §19): unstable when some mode is clearly outside
    the unit circle (even if another is within its error of it), stable only when every
    mode is clearly inside, undetermined when none is clearly outside and one is within
    its error of the circle."""
    if clearly_outside(found):
        return "unstable"
    return "undetermined" if on_the_circle(found) else "stable"


def mode_shape(vector, x0, names, top: int = 6) -> list[dict]:
    """The mode's largest components, each in units of its state's magnitude
    (max(|x_i|, FD_FLOOR)), normalised to 1 at the largest: name, size, phase [deg]."""
    scaled = np.asarray(vector) / np.maximum(np.abs(x0), FD_FLOOR)
    scaled = scaled / np.max(np.abs(scaled))
    order = np.argsort(-np.abs(scaled), kind="stable")[:top]
    return [
        {
            "state": names[i],
            "size": float(abs(scaled[i])),
            "phase [deg]": float(np.degrees(np.angle(scaled[i]))),
        }
        for i in order
        if abs(scaled[i]) > 1e-3
    ]


# ---------------------------------------------------------------------------------------
# The operating point and the verdict of a scenario's loop

FROZEN = ("feedforward",)  # the fuzzy tuner's (Γ, K): frozen gains (docs/model.md §19)
NEWTON_STEPS = 8  # Newton steps on Φ(x) = x at rest
FIXED_POINT_TOL = 1e-6  # max_i |Φ(x)_i − x_i| / max(|x_i|, FD_FLOOR) at a fixed point
STEADY_RATIO = 0.1  # sliding: ‖x_{k+2} − 2x_{k+1} + x_k‖ below this share of ‖x_{k+1} − x_k‖


@dataclass
class Analysis:
    time: float  # s, the sample instant t_k linearised at
    phase: str  # "rest" (references constant) or "sliding"
    method: str  # "fd" or "autodiff"
    names: list[str]  # the states of x, in order
    x0: np.ndarray  # the operating point
    J: np.ndarray  # ∂Φ/∂x over those states
    modes: list[Mode]  # largest |z| first, without the decoupled constants and neutral
    neutral: list[Mode]  # z = 1 within its FD error: a continuum of rest points
    friction: str  # "slip" (Coulomb friction's slope 0) or "stick" (its tanh at q̇)
    shape: list[dict]  # the dominant mode's largest components (mode_shape)
    constants: list[str]  # passive_states: act on nothing, keep their deviation (left out)
    frozen: list[str]  # states held at their values (the tuner's)
    normal_force: float  # N, the wall's F_N at the operating point
    residual: float  # scaled ‖Φ(x) − x‖∞ at rest, second-difference ratio sliding
    problems: list[str]  # why no verdict can be given (empty: there is one)
    notes: list[str]

    @property
    def spectral_radius(self) -> float:
        return max((abs(m.z) for m in self.modes), default=0.0)

    @property
    def verdict(self) -> str:
        """undetermined without an operating point, else the modes' (verdict_of)."""
        return "undetermined" if self.problems else verdict_of(self.modes)

    @property
    def reasons(self) -> list[str]:
        """Why the verdict is what it is where it is not plain: the problems, and the
        modes within their FD error of the unit circle."""
        close = list(  # a complex pair once
            dict.fromkeys(
                f"|z| = {abs(m.z):.8f} is within its FD error {m.error:.1g} of the unit circle"
                for m in on_the_circle(self.modes)
            )
        )
        if close and clearly_outside(self.modes):
            close.append(f"another mode is clearly outside (ρ = {self.spectral_radius:.6f})")
        return self.problems + close

    def as_dict(self) -> dict:
        return {
            "verdict": self.verdict,
            "problems": self.problems,
            "reasons": self.reasons,
            "notes": self.notes,
            "time [s]": self.time,
            "phase": self.phase,
            "method": self.method,
            "friction": self.friction,
            "spectral_radius": self.spectral_radius,
            "normal_force [N]": self.normal_force,
            "residual": self.residual,
            "dominant_mode": {**self.modes[0].as_dict(), "shape": self.shape}
            if self.modes
            else None,
            "modes": [m.as_dict() for m in self.modes],
            "neutral_modes": [m.as_dict() for m in self.neutral],
            "states": {n: float(v) for n, v in zip(self.names, self.x0, strict=True)},
            "constants": self.constants,
            "frozen": self.frozen,
            "fd_rule": f"h_i = {FD_RELATIVE:g} · max(|x_i|, {FD_FLOOR:g})",
            "integration": f"{SCHEME}, fixed step T/{SUBSTEPS}",
        }


def passive_states(J: np.ndarray) -> np.ndarray:
    """States whose column of J is that of the identity: they act on no other state and
    keep their own deviation (the wall law's placeholder states; an integrator whose
    gain is 0, as ∫e_F with k_If = 0). Their eigenvalue 1 is no mode of the loop, and
    they need no fixed point (∫e_F keeps summing a steady force error)."""
    eye = np.eye(J.shape[0])
    return np.array([np.allclose(J[:, i], eye[:, i], atol=1e-9) for i in range(J.shape[0])])


def _scaled(v, x) -> float:
    return float(np.max(np.abs(v) / np.maximum(np.abs(x), FD_FLOOR)))


def operating_context(scenario, at: float, built):
    """The context of `built` (scenario's diagram) simulated, with the scenario's own
    simulator settings, to the sample instant t_k nearest `at`, its sample pending."""
    from pydrake.systems.analysis import ApplySimulatorConfig

    from contour_tracking.diagrams.build import start_positions

    simulator = Simulator(built.diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    plant = built.diagram.GetSubsystemByName("arm")
    plant.SetPositions(plant.GetMyMutableContextFromRoot(context), start_positions(scenario))
    simulator.AdvanceTo(round(at / built.period) * built.period)
    return context


FRICTIONS = ("slip", "stick")


def linearised(scenario, friction: str):
    """The scenario whose loop is linearised: the sensor's noise off (an input of the
    loop, not a state); with friction "slip" no Coulomb friction: its torque
    F_c·tanh(q̇/v_q) has slope F_c/v_q·sech²(q̇/v_q), 0 to double precision once
    |q̇| ≫ v_q (the cruise: 0.004 and 0.04 rad/s against v_q = 0.001), and for an
    oscillation of torque-free speed amplitude A ≫ v_q through q̇ = 0 its describing-
    function gain is 4F_c/(πA) → 0 (docs/model.md §19)."""
    from contour_tracking.diagrams.scenario import NoFriction

    scenario = replace(scenario, sensor=replace(scenario.sensor, noise_std=0.0))
    return replace(scenario, friction=NoFriction()) if friction == "slip" else scenario


def analyse(
    scenario,
    at: float,
    method: str = "auto",
    start=None,
    friction: str = "slip",
    zero=(),
    frozen_time: bool = False,
) -> Analysis:
    """The loop of `scenario` linearised over one period at t_k ≈ `at`. The operating
    point is the simulated state there (with `start`, another scenario, when given: a
    stable neighbour whose values of the states both have, by name, are the first
    guess, e.g. a run without the computation delay, whose line then holds its input
    there, as at rest); at rest it is refined to Φ's fixed point by Newton steps.
    `friction`:
    "slip" linearises the joints sliding (the Coulomb friction's slope 0), "stick" at
    the operating speed's tanh slope (at rest the stiff stick region). See
    `linearised`. `zero`: name endings of states set to 0 in the first guess (e.g. the
    derivative memory d_F, d_V). `frozen_time`: a sliding point that is no steady
    slide (on an arc) is judged by its frozen-time Jacobian, with a note saying so,
    instead of not at all (docs/model.md §19)."""
    from contour_tracking.diagrams.build import build_diagram
    from contour_tracking.systems.planar_arm import motor_limits

    notes = []
    if scenario.sensor.noise_std > 0.0:
        notes.append("the sensor's noise is off: it is an input of the loop, not a state")
    has_friction = getattr(scenario.friction, "velocity_scale", None)
    if friction == "slip" and has_friction:
        notes.append(
            "the joint friction is linearised sliding: Coulomb slope 0 (the cruise's, "
            "and an oscillation's much larger than velocity_scale)"
        )
    scenario = linearised(scenario, friction)
    built = build_diagram(scenario)
    context = operating_context(scenario, at, built)
    if start is not None:  # its values of the states it shares by name
        start = linearised(start, friction)
        start_built = build_diagram(start)
        theirs = dict(
            zip(
                [e.name for e in state_entries(start_built.diagram)],
                get_state(operating_context(start, at, start_built)),
                strict=True,
            )
        )
        guess = get_state(context)
        shared = [
            (i, e.name) for i, e in enumerate(state_entries(built.diagram)) if e.name in theirs
        ]
        if not shared:
            raise ValueError("the start scenario shares no state with the scenario")
        for i, name in shared:
            guess[i] = theirs[name]
        set_state(context, guess)
        for leaf in _leaves(built.diagram):  # a delay line it lacks holds its input, as at rest
            if isinstance(leaf, DiscreteTimeDelay) and f"{_path(leaf)}.x[0]" not in theirs:
                own = leaf.GetMyMutableContextFromRoot(context)
                held = leaf.get_input_port().Eval(own)
                line = own.get_mutable_discrete_state(0)
                line.SetFromVector(np.tile(held, line.size() // held.size))
    if zero:  # states set to 0 in the first guess, e.g. the derivative's memory
        guess = get_state(context)
        named = [i for i, e in enumerate(state_entries(built.diagram)) if e.name.endswith(zero)]
        if not named:
            raise ValueError(f"no state named *{' or *'.join(zero)}")
        guess[named] = 0.0
        set_state(context, guess)
    diagram = built.diagram
    wall = diagram.GetSubsystemByName("wall")
    references = diagram.GetSubsystemByName("references")
    ref_t = references.GetOutputPort("references").Eval(references.GetMyContextFromRoot(context))[
        1
    ]
    phase = "sliding" if abs(ref_t) > 0.0 else "rest"
    phi = PeriodMap(diagram, context, built.period, FROZEN)
    problems = []

    def force(ctx) -> float:
        return float(
            wall.GetOutputPort("normal_contact_force").Eval(wall.GetMyContextFromRoot(ctx))[0]
        )

    left = []  # a perturbed period out of contact, about the latest point's Jacobian

    def check():
        if force(phi.end_context) <= 0.0:
            left.append(True)

    J, used = jacobian(phi, method, check)
    x = phi.x0
    if phase == "rest":  # Newton on Φ(x) = x, J refreshed each step
        for _ in range(NEWTON_STEPS):
            act = ~passive_states(J)
            g = (phi(x) - x)[act]
            residual = _scaled(g, x[act])
            if residual < FIXED_POINT_TOL:
                break
            x = x.copy()
            x[act] -= np.linalg.lstsq(J[np.ix_(act, act)] - np.eye(g.size), g, rcond=None)[0]
            full = phi.x_all.copy()
            full[phi.free] = x
            set_state(context, full)
            phi = PeriodMap(diagram, context, built.period, FROZEN)
            left.clear()  # the earlier guesses' periods are not this point's
            J, used = jacobian(phi, method, check)
        if residual >= FIXED_POINT_TOL:
            problems.append(
                f"no fixed point of the one-period map near the state at t = "
                f"{phi.base.get_time():g} s (scaled residual {residual:.2g} after "
                f"{NEWTON_STEPS} Newton steps): not periodic"
            )
    else:
        x1 = phi(x)
        x2 = phi(x1)
        first, second = _scaled(x1 - x, x), _scaled(x2 - 2 * x1 + x, x)
        residual = second / first if first > 0 else 0.0
        if residual > STEADY_RATIO:
            unsteady = (
                f"not a steady slide at t = {phi.base.get_time():g} s: the state's second "
                f"difference is {residual:.2g} of its first (> {STEADY_RATIO})"
            )
            if frozen_time:
                notes.append(
                    f"{unsteady}: no fixed point or periodic orbit, so the verdict is the "
                    "frozen-time Jacobian's, an indicator only (a time-varying loop can "
                    "diverge with every frozen ρ < 1)"
                )
            else:
                problems.append(f"{unsteady}: not periodic")
    controller = diagram.GetSubsystemByName("controller")
    command = controller.GetOutputPort("joint_torque_command").Eval(
        controller.GetMyContextFromRoot(phi.base)
    )
    limits = np.asarray(motor_limits(scenario.arm), dtype=float)
    if np.any(np.abs(command) >= limits):
        values, bounds = (", ".join(f"{v:.4g}" for v in c) for c in (command, limits))
        problems.append(
            f"the torque command ({values}) N·m at t = {phi.base.get_time():g} s is at the "
            f"motors' limits (±({bounds})): the clamp holds the torque and opens the loop "
            "there, no operating point of it"
        )
    normal_force = force(phi.base)
    if normal_force <= 0.0:
        problems.append(
            f"out of contact at t = {phi.base.get_time():g} s (F_N = {normal_force:g} N): "
            "the contact's linearisation holds only while it is active"
        )
    elif left:
        problems.append("a perturbed period left the contact: the contact is not smooth here")
    constant = passive_states(J)
    keep = ~constant
    all_modes, vectors = modes(J[np.ix_(keep, keep)], built.period)
    if used == "fd":
        coarse = fd_jacobian(phi, phi.x0, check, FD_COARSE)
        all_modes = with_errors(all_modes, coarse[np.ix_(keep, keep)])
    neutral = [abs(m.z - 1.0) <= m.error for m in all_modes]
    vectors = vectors[:, [not n for n in neutral]]
    neutral_modes = [m for m, n in zip(all_modes, neutral, strict=True) if n]
    all_modes = [m for m, n in zip(all_modes, neutral, strict=True) if not n]
    if neutral_modes:
        notes.append(
            f"{len(neutral_modes)} neutral mode(s), z = 1 within the FD error: a "
            "continuum of rest points (e.g. the position along the wall, which the "
            "velocity loop's ∫e_V does not fix), neither growing nor decaying"
        )
    kept_names = [n for n, k in zip(phi.names, keep, strict=True) if k]
    shape = mode_shape(vectors[:, 0], phi.x0[keep], kept_names) if all_modes else []
    if phase == "rest" and has_friction and friction == "stick":
        notes.append(
            "at rest the joint friction's tanh is linearised at q̇ = 0: a stiff viscous "
            f"stick region, slopes Fc/velocity_scale = {scenario.friction.Fc1 / has_friction:g} "
            f"and {scenario.friction.Fc2 / has_friction:g} N·m·s/rad"
        )
    return Analysis(
        time=phi.base.get_time(),
        phase=phase,
        method=used,
        names=kept_names,
        x0=phi.x0[keep],
        J=J[np.ix_(keep, keep)],
        modes=all_modes,
        neutral=neutral_modes,
        friction=friction,
        shape=shape,
        constants=[n for n, c in zip(phi.names, constant, strict=True) if c],
        frozen=[n for n, f in zip([e.name for e in phi.entries], phi.free, strict=True) if not f],
        normal_force=normal_force,
        residual=residual,
        problems=problems,
        notes=notes,
    )


def figure(analysis: Analysis, path, title: str) -> None:
    """The eigenvalues against the unit circle, the dominant one labelled."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.5, 5.5))
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    angle = np.linspace(0.0, 2.0 * np.pi, 400)
    ax.plot(np.cos(angle), np.sin(angle), "k-", lw=0.8, label="unit circle")
    z = np.array([m.z for m in analysis.modes])
    outside = np.abs(z) >= 1.0
    ax.plot(z[~outside].real, z[~outside].imag, "o", color="tab:blue", label="|z| < 1")
    ax.plot(z[outside].real, z[outside].imag, "x", color="tab:red", ms=9, label="|z| ≥ 1")
    for m in analysis.modes[:6]:
        text = "deadbeat" if m.frequency is None else f"{m.frequency:.3g} Hz, ζ={m.damping:.2f}"
        ax.annotate(
            text, (m.z.real, m.z.imag), fontsize=7, xytext=(4, 4), textcoords="offset points"
        )
    ax.set_aspect("equal")
    ax.set_xlim(-1.15, 1.15)
    ax.set_ylim(-1.15, 1.15)
    ax.set_xlabel("Re z")
    ax.set_ylabel("Im z")
    ax.set_title(f"{title}\nρ = {analysis.spectral_radius:.6f}: {analysis.verdict}", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def summary(analysis: Analysis) -> str:
    """A few lines for the terminal."""
    lines = [
        f"operating point: t = {analysis.time:g} s, {analysis.phase}, F_N = "
        f"{analysis.normal_force:.3f} N; Jacobian by {analysis.method} over "
        f"{len(analysis.names)} states",
        f"spectral radius {analysis.spectral_radius:.6f}: {analysis.verdict}",
    ]
    lines += [f"  not judged: {p}" for p in analysis.problems]
    lines += [f"  {r}" for r in analysis.reasons[len(analysis.problems) :]]
    for m in analysis.modes[:6]:
        what = "deadbeat" if m.frequency is None else f"{m.frequency:.4g} Hz, ζ = {m.damping:.3f}"
        lines.append(f"  |z| = {abs(m.z):.6f} ± {m.error:.1g}  {what}")
    lines += [f"  neutral: z = {m.z.real:.9f} ± {m.error:.1g}" for m in analysis.neutral]
    shape = ", ".join(
        f"{c['state']} {c['size']:.2g}∠{c['phase [deg]']:.0f}°" for c in analysis.shape
    )
    lines.append(f"dominant mode: {shape}")
    lines += [f"note: {n}" for n in analysis.notes]
    return "\n".join(lines)
