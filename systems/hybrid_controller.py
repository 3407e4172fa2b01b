"""Discrete hybrid force/velocity controller (thesis eq. 3.2.3-3.2.13).

τ = J_Mᵀ (U_PID + K_R·R): a PID on the tangential velocity error and one on the normal
force error, plus feedforward K_R = diag(k_V, k_F) of the references R = (ref_t, ref_n),
mapped to a Cartesian tip force along the wall's tangent and into the wall, then to joint
torque. Sampled every `period` with the torque held in between (zero-order hold).
"""

import copy
import math
from dataclasses import dataclass, field

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.contour import ContourGeometry, as_surface
from contour_tracking.systems.controller_contract import stacked_inputs
from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
    torque_limits,
)
from contour_tracking.systems.port_layout import STACKED_INPUT, STACKED_STATE, Layout
from contour_tracking.systems.task_frame import EstimatedFrame, KnownFrame, TaskFrame
from contour_tracking.systems.wall_line import WallLine


@dataclass
class LowPassDerivative(Checked):
    """First-order low-pass on the one-step difference of each error (eq. 3.2.10's E')."""

    # Hz. The default is the calibration study's choice against chapter 3, which admits
    # only cut-offs whose neighbours on its grid are stable too; the derivative study
    # checks it lies inside the stable band of both scenarios (docs/calibration.md,
    # docs/derivative_study.md).
    cutoff: float = 3.0

    def errors(self, path: str) -> list[ParameterError]:
        return positive(f"{path}.cutoff", self.cutoff, "Hz")


@dataclass
class RawDifference(Checked):
    """E' as the raw one-step difference (e_k − e_{k−1}) / T: unstable at the thesis's
    k_Df = 0.1 (docs/model.md §8.2), kept selectable to show it."""

    def errors(self, path: str) -> list[ParameterError]:
        return []  # no fields


@dataclass
class HybridControllerParameters(Checked):
    """Table 3.2.2 gains, matched to their signal by name (docs/model.md §8.5)."""

    k_Pf: float = 2.0  # force P gain, N/N (dimensionless)
    k_If: float = 0.0  # force I gain, N/(N·s) = 1/s
    k_Df: float = 0.1  # force D gain, N/(N/s) = s
    k_Pv: float = 1000.0  # velocity P gain, N·s/m
    k_Iv: float = 100.0  # velocity I gain, N/m
    k_Dv: float = 3.0  # velocity D gain, N·s²/m
    period: float = 0.002  # s, sampling period T (the thesis's DSP rate)
    derivative: LowPassDerivative | RawDifference = field(default_factory=LowPassDerivative)
    # The task frame (n̂, t̂): the contour's at the measured tip, or estimated (docs/model.md §7).
    frame: KnownFrame | EstimatedFrame = field(default_factory=KnownFrame)
    # N·m, (base, elbow) saturation, e.g. (200.0, 40.0) for the motor capacities;
    # None applies no saturation.
    torque_limits: list[float] | None = None

    def errors(self, path: str) -> list[ParameterError]:
        gain = " (a negative gain is positive feedback)"
        errors = [
            *non_negative(f"{path}.k_Pf", self.k_Pf, "N/N", gain),
            *non_negative(f"{path}.k_If", self.k_If, "1/s", gain),
            *non_negative(f"{path}.k_Df", self.k_Df, "s", gain),
            *non_negative(f"{path}.k_Pv", self.k_Pv, "N·s/m", gain),
            *non_negative(f"{path}.k_Iv", self.k_Iv, "N/m", gain),
            *non_negative(f"{path}.k_Dv", self.k_Dv, "N·s²/m", gain),
            *positive(f"{path}.period", self.period, "s"),
            *self.derivative.errors(f"{path}.derivative"),
            *self.frame.errors(f"{path}.frame"),
            *torque_limits(f"{path}.torque_limits", self.torque_limits),
        ]
        return errors


class HybridController(LeafSystem):
    """Hybrid force/velocity control law with feedforward (thesis eq. 3.2.3-3.2.13).

    .. pydrake_system::
        name: HybridController
        input_ports:
        - inputs
        output_ports:
        - state

    One stacked input and one discrete state vector, as `input_layout` and
    `state_layout` say (a LeafSystem pays per port and per state group it touches,
    systems/port_layout.py); in a diagram it sits inside NamedPorts, whose ports carry
    the names below. Inputs: arm_state (q1, q2, q̇1, q̇2) [rad, rad/s]; force_measured,
    the sensed contact force F on the tool [N], world frame, whose component along the
    controller's own normal is its F_N = F·n (docs/model.md §8.1; on the thesis wall exactly the
    wall's F_N); references (ref_n [N], ref_t [m/s], s_ref [m]), s_ref a position along
    the wall tangent t (systems/references.py); feedforward_gains (k_V, k_F), read at each
    sample instant t_k as the gains K(k) of that sample (the fuzzy tuner computes them at
    t_k from this controller's sample k − 1, eq. 4.2).
    Outputs, slices of the state: joint_torque_command τ [N·m] (saturated when
    torque_limits is set), u_pid (U_PID_V, U_PID_F) [N], tracking_errors (e_V [m/s],
    e_F [N], e_s [m]) with e_s = s_ref − s, s the arc length of the contour point closest
    to the tip (t·p on a straight wall), and with an estimated frame task_frame (n̂_x,
    n̂_y, θ, ŝ). The normal n and tangent t are the wall's at the measured tip.

    Every output is state updated each period, so none has direct feedthrough. The
    state's `memory` is (∫e_V, ∫e_F, d_V, d_F, has_previous); tracking_errors' e_V, e_F
    also serve as e_{k-1} at the next sample.
    """

    def __init__(
        self,
        *,
        l1: float,
        l2: float,
        wall: ContourGeometry | WallLine,
        params: HybridControllerParameters,
    ):
        super().__init__()
        params.validate()
        self._l1, self._l2 = l1, l2
        self._params = copy.deepcopy(params)  # immune to later edits of the caller's
        # α = exp(−2π f_c T): pole of the first-order low-pass; α = 0 is the raw difference.
        self._alpha = (
            math.exp(-2.0 * math.pi * params.derivative.cutoff * params.period)
            if isinstance(params.derivative, LowPassDerivative)
            else 0.0
        )
        # The task frame (docs/model.md §7): the contour's at the measured tip, or estimated, with
        # its entry in the state (systems/task_frame.py).
        self._frame = TaskFrame(params.frame, as_surface(wall), params.period)

        self.input_layout = stacked_inputs(
            "arm_state", "force_measured", "references", "feedforward_gains"
        )
        # The order _update unpacks and stores.
        self.state_layout = Layout(
            (
                ("joint_torque_command", 2),
                ("u_pid", 2),
                ("tracking_errors", 3),
                ("memory", 5),  # ∫e_V [m], ∫e_F [N·s], d_V [m/s²], d_F [N/s], has_previous
                *self._frame.state_entries,
            ),
            labels=(("memory", ("∫e_V", "∫e_F", "d_V", "d_F", "has_previous")),),
        )
        shown = tuple(name for name in self.state_layout.names if name != "memory")
        self.split_outputs = {STACKED_STATE: (self.state_layout, shown)}
        self._inputs = self.DeclareVectorInputPort(STACKED_INPUT, self.input_layout.size)
        state = self.DeclareDiscreteState(self.state_layout.size)
        self.DeclareStateOutputPort(STACKED_STATE, state)
        # Offset 0: the first sample is at t = 0; τ is held until the next (ZOH).
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._update)

    def _update(self, context, discrete_state):
        # Runs every sample (5 000 times in a thesis run): Python floats, one Eval of
        # the stacked input and one view of the state: 6.8 µs an update against 20.6 µs
        # with four ports and four state groups (measured alone, inputs fixed).
        p = self._params
        T, alpha = p.period, self._alpha
        q1, q2, v1, v2, Fx, Fy, ref_n, ref_t, ref_s, k_V, k_F = self._inputs.Eval(context).tolist()
        # Drake fills discrete_state with the state before the update, sample k − 1's
        # (LeafSystem::DispatchDiscreteVariableUpdateHandler), so it is read from there.
        state = discrete_state.get_mutable_value()
        _, _, _, _, e_V_prev, e_F_prev, _, I_V, I_F, d_V, d_F, has_previous, *frame = (
            state.tolist()
        )
        has_previous = has_previous > 0.5

        (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._l1, self._l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        (nx, ny), (tx, ty), s, frame = self._frame.sample(
            frame, has_previous, ref_s, x, y, Fx, Fy, vx, vy
        )
        F_N = Fx * nx + Fy * ny  # the measured force along the frame's normal
        e_V = ref_t - (tx * vx + ty * vy)  # eq. 3.2.7, tangential component of J_M q̇
        e_F = ref_n - F_N  # eq. 3.2.8
        e_s = ref_s - s  # along the contour: s_ref − s
        I_V += T * e_V
        I_F += T * e_F
        # E' (eq. 3.2.10): d_k = α·d_{k-1} + (1 − α)·(e_k − e_{k-1})/T, α = 0 the raw
        # difference; 0 at the first sample, which has no e_{k-1}. A has_previous flag in
        # the state (not an initialization event) keeps this right for any Context,
        # including ones stepped by hand with EvalUniquePeriodicDiscreteUpdate.
        if has_previous:
            d_V = alpha * d_V + (1.0 - alpha) * (e_V - e_V_prev) / T
            d_F = alpha * d_F + (1.0 - alpha) * (e_F - e_F_prev) / T
        else:
            d_V = d_F = 0.0

        # eq. 3.2.10, each gain with its own signal.
        u_V = p.k_Pv * e_V + p.k_Iv * I_V + p.k_Dv * d_V
        u_F = p.k_Pf * e_F + p.k_If * I_F + p.k_Df * d_F

        # eq. 3.2.3: U_PID + K_R·R along (t, −n), then τ = J_Mᵀ F.
        f_t = u_V + k_V * ref_t
        f_n = u_F + k_F * ref_n  # pushes into the solid, along −n
        tau1, tau2 = jacobian_transpose_times(J, f_t * tx - f_n * nx, f_t * ty - f_n * ny)
        if p.torque_limits is not None:
            lim1, lim2 = p.torque_limits
            tau1 = min(max(tau1, -lim1), lim1)
            tau2 = min(max(tau2, -lim2), lim2)

        state[:] = (tau1, tau2, u_V, u_F, e_V, e_F, e_s, I_V, I_F, d_V, d_F, 1.0, *frame)
