"""Parallel force/position control (Chiaverini & Sciavicco 1993), sampled every `period`.

A position PD and a force PI act in parallel on the same directions; along the normal
the force loop's integral dominates the (soft) position spring, so the force reference
wins over the position reference there. Works with the known contour and with the
estimated frame.

At first contact behind a guarded approach (systems/guarded_approach.py, docs/model.md
§18.2): the active damping is the approach law's b_a on the penetration rate while the
handover weight w < 1, and the force reference ramps from the measured force to ref_n
over ramp_time; its ∫e_F is 0 at the switch (ref_n = F_s before it, e_F = 0); its
position terms have run throughout.
"""

from dataclasses import dataclass, field

from contour_tracking.systems.contour import ContourGeometry
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
)
from contour_tracking.systems.planar_arm import UrdfArm
from contour_tracking.systems.sampled_controller import Sample, SampledController, sampling_errors
from contour_tracking.systems.task_frame import EstimatedFrame, KnownFrame
from contour_tracking.systems.wall_line import WallLine


@dataclass
class ParallelControllerParameters(Checked):
    """Gains of the parallel law (ParallelController's equation)."""

    # Starting values, stable and in contact on thesis_ch3 and circle_convex, known and
    # estimated frame (tests/test_baseline_controllers.py); a later tuning command
    # chooses the benchmark's gains.
    stiffness_tangent: float = 2000.0  # K_pt, N/m
    stiffness_normal: float = 200.0  # K_pn, N/m: small, the force integral dominates
    damping: float = 100.0  # K_d, N·s/m, on the whole velocity error
    force_proportional: float = 0.5  # k_PF, N/N
    force_integral: float = 5.0  # k_IF, 1/s
    period: float = 0.002  # s, sampling period T
    # The task frame (n̂, t̂): the contour's at the measured tip, or estimated (docs/model.md §7).
    frame: KnownFrame | EstimatedFrame = field(default_factory=KnownFrame)
    # N·m, (base, elbow) saturation; None applies no saturation.
    torque_limits: list[float] | None = None

    def loop_gains(self):
        """(C_F, C_x, C_t) of s, the law linearised (docs/model.md §12.3): the force PI
        beside the normal and tangential spring-damper."""
        return (
            lambda s: self.force_proportional + self.force_integral / s,
            lambda s: self.stiffness_normal + self.damping * s,
            lambda s: self.stiffness_tangent + self.damping * s,
        )

    def errors(self, path: str) -> list[ParameterError]:
        gain = " (a negative gain is positive feedback)"
        return [
            *non_negative(f"{path}.stiffness_tangent", self.stiffness_tangent, "N/m", gain),
            *non_negative(f"{path}.stiffness_normal", self.stiffness_normal, "N/m", gain),
            *non_negative(f"{path}.damping", self.damping, "N·s/m", gain),
            *non_negative(f"{path}.force_proportional", self.force_proportional, "N/N", gain),
            *non_negative(f"{path}.force_integral", self.force_integral, "1/s", gain),
            *sampling_errors(path, self),
        ]


class ParallelController(SampledController):
    """Parallel force/position control (Chiaverini & Sciavicco 1993): a position PD and
    a force PI with feedforward, side by side.

    .. pydrake_system::
        name: ParallelController
        input_ports:
        - arm_state
        - force_measured
        - references
        output_ports:
        - joint_torque_command
        - tracking_errors

    Each sample k, with p the tip, ṗ its velocity, (n, t) the controller's frame,
    e_F = ref_n − F·n and T the period:

        F_cmd = K_pt·((x_r − p)·t)·t + K_pn·((x_r − p)·n)·n + K_d·(v_r − ṗ)
              − (ref_n + k_PF·e_F + k_IF·Σ_{j≤k} e_F,j·T)·n,      τ = J_Mᵀ F_cmd

    with v_r = ref_t·t. Known frame: x_r = c(s_ref), the contour point at s_ref, and
    (n, t) the contour's at the tip. Estimated frame: the contour is unknown, so
    x_r = p + e_s·t̂ (no normal position error; e_s = s_ref − ŝ) and (n, t) = (n̂, t̂).
    The sum is the backward rectangle (sample k included), kept in the memory state.

    Along the normal the two loops conflict when x_r is not where the force puts the
    tool (x_r lies on the contour, the tool presses δ = ref_n/k_wall into it); the
    force integral grows without bound against any constant position error, so it
    dominates: at rest F_N = ref_n exactly, and the position loop's K_pn (small by
    default) only shapes the transient. F_N = F·n and the errors are those of every
    sampled controller (systems/sampled_controller.py).
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        wall: ContourGeometry | WallLine,
        params: ParallelControllerParameters,
        arm: UrdfArm | None = None,
    ):
        super().__init__(
            l1=l1,
            l2=l2,
            wall=wall,
            params=params,
            arm=arm,
            memory_size=1,
            memory_names=("∫e_F",),
        )
        p = self._params
        self._known = isinstance(p.frame, KnownFrame)
        self._gains = (
            p.stiffness_tangent,
            p.stiffness_normal,
            p.damping,
            p.force_proportional,
            p.force_integral,
            p.period,
        )

    def _law(self, k: Sample, memory: list[float]) -> tuple[float, float, tuple, list[float]]:
        K_pt, K_pn, K_d, k_PF, k_IF, T = self._gains
        (I_F,) = memory
        I_F += T * k.e_F  # Σ e_F·T [N·s]
        if self._known:
            cx, cy = self._surface.point_at(k.ref_s)
            ex, ey = cx - k.x, cy - k.y  # x_r − p
            e_t, e_n = ex * k.tx + ey * k.ty, ex * k.nx + ey * k.ny
        else:
            e_t, e_n = k.e_s, 0.0  # x_r − p = e_s·t̂
        f_n = K_pn * e_n - (k.ref_n + k_PF * k.e_F + k_IF * I_F)
        f_t = K_pt * e_t
        f_x = f_n * k.nx + f_t * k.tx + K_d * (k.ref_t * k.tx - k.vx)
        f_y = f_n * k.ny + f_t * k.ty + K_d * (k.ref_t * k.ty - k.vy)
        return f_x, f_y, (), [I_F]
