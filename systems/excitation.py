"""An identification experiment: a joint-space multi-sine, then a press on the wall with a
multi-sine force (docs/model.md §20.4).

Not a force controller for tracking: it drives the arm so that a log excites the
parameters `contour identify` fits (joint friction and damping, the wall's k and k_b).
It registers itself as the controller choice `joint_excitation` when imported, as a
plug-in does (diagrams/plugins.py), so the benchmark and the tuner, which list every
registered controller, do not see it unless a scenario names it under `plugins:`
(identification/excitation.yaml does).

Phases, with q_f the joints that put the tip at `free_tip` and q_c those at the contour
point closest to it: from the start pose to q_f (a quintic in `move_time`); around q_f
the multi-sine of `free_time` (each joint a sum of sines of `frequencies` with Schroeder
phases, windowed by sin² so it starts and ends at rest); to q_c (a quintic in
`move_time`); at q_c the press, a Cartesian force −n·F_p(t) along the inward normal,
F_p = press_force + press_amplitude·(mean of sines of `press_frequencies`), ramped in
over `move_time`. Every sample τ = K_p(q_ref − q) + K_d(q̇_ref − q̇) + J_Mᵀ(−n F_p).
"""

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.choices import CONTROLLERS
from contour_tracking.systems.kinematics import (
    inverse_kinematics,
    jacobian_transpose_times,
    tool_tip_jacobian,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    pair,
    positive,
)
from contour_tracking.systems.registry import Choice


@dataclass
class JointExcitationParameters(Checked):
    """The experiment's timing, amplitudes and joint PD gains."""

    period: float = 0.002  # s, sampling period T
    kp: list[float] = field(default_factory=lambda: [1500.0, 60.0])  # N·m/rad, (base, elbow)
    kd: list[float] = field(default_factory=lambda: [80.0, 3.0])  # N·m·s/rad, (base, elbow)
    free_tip: list[float] = field(default_factory=lambda: [0.25, 0.30])  # m, multi-sine centre
    amplitudes: list[float] = field(default_factory=lambda: [0.2, 0.4])  # rad, per joint
    frequencies: list[float] = field(default_factory=lambda: [0.3, 0.7, 1.3, 2.1])  # Hz, sines
    move_time: float = 1.0  # s, each quintic move, and the press's ramp
    free_time: float = 6.0  # s, the multi-sine
    press_force: float = 40.0  # N, mean normal force of the press
    press_amplitude: float = 35.0  # N, of the force multi-sine (F_p stays ≥ 5 N)
    # Hz; below the filter's band edge (docs/model.md §20.2), and with a common period of
    # 10 s, longer than the press, so the encoder's quantisation does not repeat.
    press_frequencies: list[float] = field(default_factory=lambda: [3.1, 7.3, 11.7])

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *positive(f"{path}.period", self.period, "s"),
            *pair(f"{path}.kp", self.kp, "(base, elbow) in N·m/rad"),
            *pair(f"{path}.kd", self.kd, "(base, elbow) in N·m·s/rad"),
            *pair(f"{path}.free_tip", self.free_tip, "(x, y) in m"),
            *pair(f"{path}.amplitudes", self.amplitudes, "(base, elbow) in rad"),
            *positive(f"{path}.move_time", self.move_time, "s"),
            *positive(f"{path}.free_time", self.free_time, "s"),
            *non_negative(f"{path}.press_force", self.press_force, "N"),
            *non_negative(f"{path}.press_amplitude", self.press_amplitude, "N"),
        ]


def _quintic(s: float) -> tuple[float, float]:
    """(h, dh/ds) of the rest-to-rest quintic h = 10s³ − 15s⁴ + 6s⁵ on s ∈ [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s * s), 30.0 * s * s * (1.0 - s) ** 2


class JointExcitationController(LeafSystem):
    """The experiment of the module docstring, sampled every `period` from t = 0.

    .. pydrake_system::
        name: JointExcitationController
        input_ports:
        - arm_state
        output_ports:
        - joint_torque_command
    """

    def __init__(self, *, l1: float, l2: float, wall, start, params: JointExcitationParameters):
        super().__init__()
        params.validate()
        self._p, self._l1, self._l2 = params, l1, l2
        elbow = start.elbow_sign
        self._q0 = np.array(inverse_kinematics(*start.tip, l1, l2, elbow))
        self._qf = np.array(inverse_kinematics(*params.free_tip, l1, l2, elbow))
        frame = wall.frame(*params.free_tip)
        nx, ny = (float(c) for c in frame.normal)
        depth = float(frame.penetration)  # < 0 off the wall: c = p + δ·n
        contact = (params.free_tip[0] + depth * nx, params.free_tip[1] + depth * ny)
        self._qc = np.array(inverse_kinematics(*contact, l1, l2, elbow))
        self._normal = (nx, ny)
        n = len(params.frequencies)
        # Schroeder phases (low crest factor), the elbow's shifted by a quarter period.
        self._phases = np.array(
            [[math.pi * i * (i + 1) / n + j * math.pi / 2 for i in range(n)] for j in range(2)]
        )
        self._omega = 2.0 * math.pi * np.array(params.frequencies)
        self._press_omega = 2.0 * math.pi * np.array(params.press_frequencies)
        self._arm_state = self.DeclareVectorInputPort("arm_state", 4)
        state = self.DeclareDiscreteState(2)
        self.DeclareStateOutputPort("joint_torque_command", state)
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._update)

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        """(q_ref, q̇_ref, F_p) at time t [s]."""
        p = self._p
        t1 = p.move_time
        t2 = t1 + p.free_time
        t3 = t2 + p.move_time
        if t < t1 or t >= t2:  # a move: start → free, or free → contact (then held)
            a, b, t0 = (self._q0, self._qf, 0.0) if t < t1 else (self._qf, self._qc, t2)
            h, dh = _quintic((t - t0) / p.move_time)
            q, v = a + h * (b - a), dh / p.move_time * (b - a)
            if t < t3:
                return q, v, 0.0
            ramp, _ = _quintic((t - t3) / p.move_time)
            sines = np.mean(np.sin(self._press_omega * (t - t3)))
            return q, v, ramp * (p.press_force + p.press_amplitude * sines)
        tau = t - t1
        w = math.sin(math.pi * tau / p.free_time) ** 2
        dw = math.pi / p.free_time * math.sin(2.0 * math.pi * tau / p.free_time)
        angle = self._omega * tau + self._phases
        amplitude = np.array(p.amplitudes)[:, None] / len(p.frequencies)
        s = (amplitude * np.sin(angle)).sum(axis=1)
        ds = (amplitude * self._omega * np.cos(angle)).sum(axis=1)
        return self._qf + w * s, dw * s + w * ds, 0.0

    def _update(self, context, discrete_state):
        q1, q2, v1, v2 = self._arm_state.Eval(context).tolist()
        q_ref, v_ref, push = self.reference(context.get_time())
        kp, kd = self._p.kp, self._p.kd
        tau = [kp[j] * (q_ref[j] - (q1, q2)[j]) + kd[j] * (v_ref[j] - (v1, v2)[j]) for j in (0, 1)]
        if push:
            J = tool_tip_jacobian(q1, q2, self._l1, self._l2)
            nx, ny = self._normal
            f1, f2 = jacobian_transpose_times(J, -nx * push, -ny * push)
            tau = [tau[0] + f1, tau[1] + f2]
        discrete_state.get_mutable_value()[:] = tau


EXCITATION = CONTROLLERS.register(
    Choice(
        "joint_excitation",
        JointExcitationParameters,
        lambda s: JointExcitationController(
            l1=s.arm.l1, l2=s.arm.l2, wall=s.wall.geometry(), start=s.start, params=s.controller
        ),
        description="identification experiment: joint multi-sine, then a multi-sine press",
    )
)
