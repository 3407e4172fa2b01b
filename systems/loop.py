"""The loop a real controller runs in (docs/model.md §21): computation delay, a
first-order actuator, quantising encoders, an estimated joint velocity, a force sensor
slower than the controller. Each is off by default (the ideal loop of the thesis), and
off adds no system to the diagram.

Every system here is a Drake primitive (C++): DiscreteTimeDelay for the delay,
Saturation then FirstOrderLowPassFilter for the actuator, a SymbolicVectorSystem for the
encoders, one discrete AffineSystem for the backward difference and its low-pass, a
ZeroOrderHold for the sensor's rate.
"""

import math
from dataclasses import dataclass

import numpy as np
from pydrake import symbolic
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    AffineSystem,
    DiscreteTimeDelay,
    FirstOrderLowPassFilter,
    Saturation,
    ZeroOrderHold,
)

from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    at_most,
    non_negative,
    within,
)
from contour_tracking.systems.wall_contact import law_system

MAX_DELAY_SAMPLES = 100  # a delay of 100 samples (0.2 s at the thesis's 2 ms) is no loop
MAX_ACTUATOR_BANDWIDTH = 1e4  # Hz: a faster lag only makes the integrator's steps tiny
MIN_ENCODER_COUNTS, MAX_ENCODER_COUNTS = 4, 2**32  # counts/rev
MAX_FORCE_SENSOR_PERIOD = 1.0  # s
SLOWEST_SENSOR = " (a force sensor read less than once a second is no force loop)"


@dataclass
class LoopParameters(Checked):
    """The imperfections of the loop around the controller (docs/model.md §21); each 0 =
    ideal, and all 0 is the thesis's loop, bit for bit.

    delay_samples: d, the computation delay: the torque command of sample k reaches the
    motors at sample k + d (eq. 21.1). actuator_bandwidth: f_c [Hz] of the first-order
    torque response τ̇ = 2π f_c (sat(τ_d) − τ), after the motors' clamp sat (eq. 21.2).
    encoder_counts: N counts per revolution; the controller reads q rounded to a whole
    count, 2π/N·round(q·N/2π) (eq. 21.3). velocity_cutoff: f_v [Hz]; 0 = the exact q̇,
    else the backward difference of the measured angle through a first-order low-pass
    of cut-off f_v, discretised exactly at the controller's period (eq. 21.4); at most
    the Nyquist frequency 1/(2·controller.period). force_sensor_period: P [s]; 0 = the
    sensor is read at each controller sample, else it samples every P (a whole multiple
    of controller.period) and the controller reads its latest sample taken before its
    own instant (eq. 21.5).
    """

    delay_samples: int = 0  # [samples] d, the computation delay
    actuator_bandwidth: float = 0.0  # Hz, f_c; 0 = the motors apply the command at once
    encoder_counts: int = 0  # [counts/rev] N; 0 = the exact angle
    velocity_cutoff: float = 0.0  # Hz, f_v; 0 = the exact joint velocity
    force_sensor_period: float = 0.0  # s, P; 0 = read at every controller sample

    @property
    def measures_state(self) -> bool:
        """Whether the controller's arm_state differs from the arm's state."""
        return self.encoder_counts > 0 or self.velocity_cutoff > 0.0

    @property
    def shapes_torque(self) -> bool:
        """Whether the applied torque differs from the clamped command."""
        return self.delay_samples > 0 or self.actuator_bandwidth > 0.0

    def errors(self, path: str) -> list[ParameterError]:
        errors = []
        if not 0 <= self.delay_samples <= MAX_DELAY_SAMPLES:
            errors.append(
                ParameterError(
                    f"{path}.delay_samples",
                    self.delay_samples,
                    f"in [0, {MAX_DELAY_SAMPLES}]",
                    "samples",
                    " (0 = no computation delay)",
                )
            )
        errors += within(
            f"{path}.actuator_bandwidth",
            self.actuator_bandwidth,
            0.0,
            MAX_ACTUATOR_BANDWIDTH,
            " Hz (0 = the motors apply the command at once)",
        )
        if self.encoder_counts != 0 and not (
            MIN_ENCODER_COUNTS <= self.encoder_counts <= MAX_ENCODER_COUNTS
        ):
            allowed = f"0 (exact) or in [{MIN_ENCODER_COUNTS}, 2^32]"
            errors.append(
                ParameterError(
                    f"{path}.encoder_counts", self.encoder_counts, allowed, "counts/rev"
                )
            )
        errors += non_negative(
            f"{path}.velocity_cutoff", self.velocity_cutoff, "Hz", " (0 = the exact q̇)"
        )
        period_path, period = f"{path}.force_sensor_period", self.force_sensor_period
        errors += non_negative(
            period_path, period, "s", " (0 = read at every controller sample)"
        ) or at_most(period_path, period, MAX_FORCE_SENSOR_PERIOD, "s", SLOWEST_SENSOR)
        return errors

    def period_errors(self, path: str, period: float) -> list[ParameterError]:
        """The checks against the controller's period T [s]: f_v ≤ 1/(2T); P a whole
        multiple of T."""
        errors = []
        nyquist = 0.5 / period
        if self.velocity_cutoff > nyquist:
            errors.append(
                ParameterError(
                    f"{path}.velocity_cutoff",
                    self.velocity_cutoff,
                    f"<= 1/(2·controller.period) = {nyquist:.12g}",
                    "Hz",
                    " (the Nyquist frequency of the controller's samples)",
                )
            )
        if self.force_sensor_period > 0.0:
            samples = self.force_sensor_period / period
            if round(samples) < 1 or abs(samples - round(samples)) > 1e-9 * samples:
                allowed = f"0 or a whole multiple of controller.period = {period!r}"
                errors.append(
                    ParameterError(
                        f"{path}.force_sensor_period", self.force_sensor_period, allowed, "s"
                    )
                )
        return errors


def computation_delay(period: float, samples: int, feeds_through: bool) -> DiscreteTimeDelay:
    """The command of sample k out over [t_{k+d}, t_{k+d+1}) (eq. 21.1), d ≥ 1: a
    DiscreteTimeDelay updating every `period`. Its d' delay steps hold d' + 1 inputs, so
    what it reads at t_k comes out over [t_{k+d'}, t_{k+d'+1}); a held command shows
    sample k − 1 at t_k (the updates at t_k read the state before them), so d' = d − 1,
    and d' = d for a command that feeds through (sample k's at t_k). The torque before
    the first delayed command is the controller's initial one."""
    return DiscreteTimeDelay(period, samples - 1 + int(feeds_through), 2)


class Actuator(Diagram):
    """τ̇ = 2π f_c (sat(τ_d) − τ), τ(0) = 0 (eq. 21.2): the motors' clamp at ±limits on
    the (delayed) command, then a first-order lag of bandwidth f_c [Hz]; the clamp comes
    first, as a current amplifier limits its current command. Its output stays within
    the limits, so the plant's own clamp leaves it as it is.

    .. pydrake_system::
        name: Actuator
        input_ports:
        - torque_command
        output_ports:
        - applied_torque
    """

    def __init__(self, *, bandwidth: float, limits: tuple[float, float]):
        super().__init__()
        builder = DiagramBuilder()
        upper = np.asarray(limits, dtype=float)
        clamp = builder.AddNamedSystem("clamp", Saturation(-upper, upper))
        lag = builder.AddNamedSystem(
            "current_loop", FirstOrderLowPassFilter(1.0 / (2.0 * math.pi * bandwidth), 2)
        )
        builder.Connect(clamp.get_output_port(), lag.get_input_port())
        builder.ExportInput(clamp.get_input_port(), "torque_command")
        builder.ExportOutput(lag.get_output_port(), "applied_torque")
        builder.BuildInto(self)


def encoder(counts: int):
    """(q1, q2, q̇1, q̇2) → (Δ·round(q1/Δ), Δ·round(q2/Δ), q̇1, q̇2), Δ = 2π/N
    (eq. 21.3): a mid-tread quantiser, error within ±Δ/2, in C++."""
    inputs = symbolic.MakeVectorContinuousVariable(4, "arm_state")
    q1, q2, v1, v2 = (symbolic.Expression(v) for v in inputs)
    step = 2.0 * math.pi / counts
    quantised = [step * symbolic.floor(q / step + 0.5) for q in (q1, q2)]
    return law_system("encoder", inputs, [*quantised, v1, v2])


def quantised(q, counts: int):
    """The encoder's reading of q [rad] (eq. 21.3); q itself when counts = 0."""
    if counts == 0:
        return np.asarray(q, dtype=float)
    step = 2.0 * math.pi / counts
    return step * np.floor(np.asarray(q, dtype=float) / step + 0.5)


def filter_coefficient(cutoff: float, period: float) -> float:
    """α = 1 − exp(−2π f_v T): the first-order low-pass of cut-off f_v [Hz] discretised
    exactly (zero-order hold) at the period T [s] (eq. 21.4)."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff * period)


def velocity_estimator(cutoff: float, period: float, q0) -> AffineSystem:
    """(q_m, ·) → (q_m, v̂) sampled every T (eq. 21.4): v̂_k = (1 − α) v̂_{k−1} +
    α (q_{m,k} − q_{m,k−1})/T, v̂_{−1} = 0, q_{m,−1} = q0, the measured start angles
    (the arm starts at rest). One discrete AffineSystem in C++: state z = q_{m,k−1} − q0,
    v̂_{k−1}; the estimate feeds through from q_m, so at t_k it is already sample k's."""
    a, T = filter_coefficient(cutoff, period), period
    eye, zero = np.eye(2), np.zeros((2, 2))
    q0 = np.asarray(q0, dtype=float)
    A = np.block([[zero, zero], [-a / T * eye, (1.0 - a) * eye]])
    B = np.block([[eye, zero], [a / T * eye, zero]])  # the input's q̇ is not read
    f0 = np.concatenate([-q0, -a / T * q0])
    C = np.block([[zero, zero], [-a / T * eye, (1.0 - a) * eye]])
    D = np.block([[eye, zero], [a / T * eye, zero]])
    y0 = np.concatenate([np.zeros(2), -a / T * q0])
    return AffineSystem(A, B, f0, C, D, y0, T)


class MeasuredState(Diagram):
    """The arm state as the controller measures it: the encoders' angles (eq. 21.3) and
    the exact q̇ or its estimate from them (eq. 21.4).

    .. pydrake_system::
        name: MeasuredState
        input_ports:
        - arm_state
        output_ports:
        - measured_state

    q0 [rad]: the start angles, the estimator's previous angle at its first sample.
    """

    def __init__(self, *, params: LoopParameters, period: float, q0):
        super().__init__()
        params.validate()
        builder = DiagramBuilder()
        systems = []
        if params.encoder_counts > 0:
            systems.append(builder.AddNamedSystem("encoder", encoder(params.encoder_counts)))
        if params.velocity_cutoff > 0.0:
            start = quantised(q0, params.encoder_counts)
            estimator = velocity_estimator(params.velocity_cutoff, period, start)
            systems.append(builder.AddNamedSystem("velocity_estimator", estimator))
        for before, after in zip(systems, systems[1:], strict=False):
            builder.Connect(before.get_output_port(), after.get_input_port())
        builder.ExportInput(systems[0].get_input_port(), "arm_state")
        builder.ExportOutput(systems[-1].get_output_port(), "measured_state")
        builder.BuildInto(self)


def sensor_hold(sensor_period: float) -> ZeroOrderHold:
    """The force sensor sampled every P and held (eq. 21.5): a ZeroOrderHold, so a
    controller sample at t_k reads the sensor's sample at the latest j·P < t_k (0 before
    the first)."""
    return ZeroOrderHold(sensor_period, 2)
