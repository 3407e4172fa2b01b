"""Discrete hybrid force/velocity controller (thesis eq. 3.2.3-3.2.13).

τ = J_Mᵀ (U_PID + K_R·R): a PID on the tangential velocity error and one on the normal
force error, plus feedforward K_R = diag(k_V, k_F) of the references R = (ref_t, ref_n),
mapped to a Cartesian tip force along the wall's tangent and into the wall, then to joint
torque. Sampled every `period` with the torque held in between (zero-order hold).

At first contact behind a guarded approach (systems/guarded_approach.py, docs/model.md
§18.2): the active damping is the approach law's b_a on the penetration rate while the
handover weight w < 1, and the force reference ramps from the measured force to ref_n
over ramp_time; its ∫e_F is 0 and its filtered d_F ≈ 0 at the switch (ref_n = F_s before
it, e_F = 0); ∫e_V and d_V have run on the true tangential errors.
"""

import math
from dataclasses import dataclass, field

from contour_tracking.systems.contour import ContourGeometry
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
    torque_limits,
)
from contour_tracking.systems.planar_arm import UrdfArm
from contour_tracking.systems.sampled_controller import Sample, SampledController
from contour_tracking.systems.task_frame import EstimatedFrame, KnownFrame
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
    # How the PID's derivative is taken: low-passed or the raw one-step difference.
    derivative: LowPassDerivative | RawDifference = field(default_factory=LowPassDerivative)
    # The task frame (n̂, t̂): the contour's at the measured tip, or estimated (docs/model.md §7).
    frame: KnownFrame | EstimatedFrame = field(default_factory=KnownFrame)
    # N·m, (base, elbow) saturation, e.g. (200.0, 40.0) for the motor capacities;
    # None applies no saturation.
    torque_limits: list[float] | None = None

    def loop_gains(self):
        """(C_F, C_x, C_t) of s, the law linearised for the loop-limits study: the normal
        command per unit force error, per unit normal position error, and the tangential
        command per unit tangential position error (eq. 3.2.10; the derivative low-pass
        s·ω_f/(s + ω_f), docs/model.md §8.2)."""
        d = self.derivative
        wf = 2 * math.pi * d.cutoff if isinstance(d, LowPassDerivative) else 0.0

        def D(s):
            return s * wf / (s + wf) if wf else s

        return (
            lambda s: self.k_Pf + self.k_If / s + self.k_Df * D(s),
            lambda s: 0.0,
            lambda s: self.k_Pv * s + self.k_Iv + self.k_Dv * s * D(s),
        )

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


class HybridController(SampledController):
    """Hybrid force/velocity control law with feedforward (thesis eq. 3.2.3-3.2.13).

    .. pydrake_system::
        name: HybridController
        input_ports:
        - inputs
        output_ports:
        - state

    A SampledController (systems/sampled_controller.py): the base reads the inputs,
    forms the sample (tip, frame, F_N = F·n, the errors) and holds τ = J_Mᵀ F_cmd,
    saturated when torque_limits is set; this class holds the law. In a diagram it sits
    inside NamedPorts, whose ports carry the names below. Inputs: arm_state (q1, q2, q̇1,
    q̇2) [rad, rad/s]; force_measured, the sensed contact force F on the tool [N], world
    frame, whose component along the controller's own normal is its F_N = F·n
    (docs/model.md §8.1; on the thesis wall exactly the wall's F_N); references (ref_n
    [N], ref_t [m/s], s_ref [m]), s_ref a position along the wall tangent t
    (systems/references.py); feedforward_gains (k_V, k_F), read at each sample instant
    t_k as the gains K(k) of that sample (the fuzzy tuner computes them at t_k from this
    controller's sample k − 1, eq. 4.2).
    Outputs, slices of the state: joint_torque_command τ [N·m], u_pid (U_PID_V, U_PID_F)
    [N], tracking_errors (e_V [m/s], e_F [N], e_s [m]) with e_s = s_ref − s, s the arc
    length of the contour point closest to the tip (t·p on a straight wall), and with an
    estimated frame task_frame (n̂_x, n̂_y, θ, ŝ). The normal n and tangent t are the
    wall's at the measured tip.

    Every output is state updated each period, so none has direct feedthrough. The
    state's `memory` is (∫e_V, ∫e_F, d_V, d_F, has_previous); tracking_errors' e_V, e_F
    also serve as e_{k-1} at the next sample.
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        wall: ContourGeometry | WallLine,
        params: HybridControllerParameters,
        arm: UrdfArm | None = None,
    ):
        super().__init__(
            l1=l1,
            l2=l2,
            wall=wall,
            params=params,
            memory_size=4,  # ∫e_V [m], ∫e_F [N·s], d_V [m/s²], d_F [N/s]
            memory_names=("∫e_V", "∫e_F", "d_V", "d_F"),
            extra_inputs=("feedforward_gains",),
            law_outputs=(("u_pid", 2),),
            arm=arm,
        )
        # α = exp(−2π f_c T): pole of the first-order low-pass; α = 0 is the raw difference.
        self._alpha = (
            math.exp(-2.0 * math.pi * params.derivative.cutoff * params.period)
            if isinstance(params.derivative, LowPassDerivative)
            else 0.0
        )

    def _law(
        self, k: Sample, memory: list[float]
    ) -> tuple[float, float, tuple[float, float], list[float]]:
        p = self._params
        T, alpha = p.period, self._alpha
        I_V, I_F, d_V, d_F = memory
        e_V, e_F = k.e_V, k.e_F  # eq. 3.2.7 (tangential component of J_M q̇), eq. 3.2.8
        e_V_prev, e_F_prev, _ = k.previous
        k_V, k_F = k.extra
        I_V += T * e_V
        I_F += T * e_F
        # E' (eq. 3.2.10): d_k = α·d_{k-1} + (1 − α)·(e_k − e_{k-1})/T, α = 0 the raw
        # difference; 0 at the first sample, which has no e_{k-1}.
        if k.has_previous:
            d_V = alpha * d_V + (1.0 - alpha) * (e_V - e_V_prev) / T
            d_F = alpha * d_F + (1.0 - alpha) * (e_F - e_F_prev) / T
        else:
            d_V = d_F = 0.0

        # eq. 3.2.10, each gain with its own signal.
        u_V = p.k_Pv * e_V + p.k_Iv * I_V + p.k_Dv * d_V
        u_F = p.k_Pf * e_F + p.k_If * I_F + p.k_Df * d_F

        # eq. 3.2.3: U_PID + K_R·R along (t, −n); the base maps F to τ = J_Mᵀ F.
        f_t = u_V + k_V * k.ref_t
        f_n = u_F + k_F * k.ref_n  # pushes into the solid, along −n
        f_x, f_y = f_t * k.tx - f_n * k.nx, f_t * k.ty - f_n * k.ny
        return f_x, f_y, (u_V, u_F), [I_V, I_F, d_V, d_F]
