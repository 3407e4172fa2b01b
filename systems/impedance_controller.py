"""Impedance control with a force setpoint (Hogan 1985), sampled every `period`.

A spring-damper between the tool and a reference point that moves along the contour,
placed inside the solid so deep that the springs in series (the controller's K_n and the
wall's nominal stiffness) press with ref_n at rest. No force feedback: the force is
whatever the impedance and the wall make of the reference's depth.

At first contact behind a guarded approach (systems/guarded_approach.py, docs/model.md
§18.2): the active damping is the approach law's b_a on the penetration rate while the
handover weight w < 1, and the force reference ramps from the measured force to ref_n
over ramp_time; its reference point lies on the contour at the switch (ref_n = F_s ≈ 0
before it) and sinks to the depth of ref_n as the reference ramps; it has no integrator
or filter.
"""

from dataclasses import dataclass, field

from contour_tracking.systems.contour import ContourGeometry
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
)
from contour_tracking.systems.planar_arm import UrdfArm
from contour_tracking.systems.sampled_controller import Sample, SampledController, sampling_errors
from contour_tracking.systems.task_frame import EstimatedFrame, KnownFrame
from contour_tracking.systems.wall_line import WallLine


@dataclass
class ImpedanceControllerParameters(Checked):
    """Gains of the impedance law (ImpedanceController's equation)."""

    # Starting values, stable and in contact on thesis_ch3 and circle_convex
    # (tests/test_baseline_controllers.py); a later tuning command chooses the
    # benchmark's gains.
    stiffness_normal: float = 2000.0  # K_n, N/m (> 0: the depth d divides by it)
    stiffness_tangent: float = 2000.0  # K_t, N/m
    damping_normal: float = 100.0  # D_n, N·s/m
    damping_tangent: float = 100.0  # D_t, N·s/m
    wall_stiffness: float = 1e5  # k_wall nominal, N/m (Table 3.2.3): sets the depth d
    period: float = 0.002  # s, sampling period T
    # Only the known contour: the reference point lies on the contour model.
    frame: KnownFrame | EstimatedFrame = field(default_factory=KnownFrame)
    # N·m, (base, elbow) saturation; None applies no saturation.
    torque_limits: list[float] | None = None

    def loop_gains(self):
        """(C_F, C_x, C_t) of s, the law linearised (docs/model.md §12.1): no force
        feedback; a spring-damper along the normal and the tangent."""
        return (
            lambda s: 0.0,
            lambda s: self.stiffness_normal + self.damping_normal * s,
            lambda s: self.stiffness_tangent + self.damping_tangent * s,
        )

    def errors(self, path: str) -> list[ParameterError]:
        gain = " (a negative gain is positive feedback)"
        depth = " (the reference depth d = ref_n·(1/K_n + 1/k_wall) divides by it)"
        return [
            *positive(f"{path}.stiffness_normal", self.stiffness_normal, "N/m", depth),
            *non_negative(f"{path}.stiffness_tangent", self.stiffness_tangent, "N/m", gain),
            *non_negative(f"{path}.damping_normal", self.damping_normal, "N·s/m", gain),
            *non_negative(f"{path}.damping_tangent", self.damping_tangent, "N·s/m", gain),
            *positive(f"{path}.wall_stiffness", self.wall_stiffness, "N/m", depth),
            *sampling_errors(
                path,
                self,
                needs_contour=(
                    "impedance control",
                    "its reference point x_r = c(s_ref) − d·n_c lies on the contour model",
                ),
            ),
        ]


class ImpedanceController(SampledController):
    """Impedance control with a force setpoint (Hogan 1985: F = K(x_r − p) + D(v_r − ṗ)).

    .. pydrake_system::
        name: ImpedanceController
        input_ports:
        - arm_state
        - force_measured
        - references
        output_ports:
        - joint_torque_command
        - tracking_errors

    Each sample, with p the tip, ṗ its velocity and (n, t) the contour's frame at the tip:

        x_r = c(s_ref) − d·n_c,   d = ref_n·(1/K_n + 1/k_wall),   v_r = ref_t·t_c
        F_cmd = K_n·((x_r − p)·n)·n + K_t·((x_r − p)·t)·t
              + D_n·((v_r − ṗ)·n)·n + D_t·((v_r − ṗ)·t)·t,      τ = J_Mᵀ F_cmd

    c(s_ref), n_c, t_c: the contour point at s_ref and its normal and tangent. At rest
    on a wall of the nominal stiffness k_wall, K_n·(d − δ) = k_wall·δ gives δ = ref_n /
    k_wall: F_N = ref_n exactly (series springs); a stiffer or softer wall, a disturbing
    force along n, or the reference's acceleration on a curve make a force error that
    nothing integrates away. F_N = F·n and the errors are those of every sampled
    controller (systems/sampled_controller.py); the known frame only.
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        wall: ContourGeometry | WallLine,
        params: ImpedanceControllerParameters,
        arm: UrdfArm | None = None,
    ):
        super().__init__(l1=l1, l2=l2, wall=wall, params=params, arm=arm, memory_size=0)
        p = self._params
        compliance = 1.0 / p.stiffness_normal + 1.0 / p.wall_stiffness  # m/N, d / ref_n
        self._gains = (
            p.stiffness_normal,
            p.stiffness_tangent,
            p.damping_normal,
            p.damping_tangent,
            compliance,
        )

    def _law(self, k: Sample, memory: list[float]) -> tuple[float, float, tuple, list[float]]:
        K_n, K_t, D_n, D_t, compliance = self._gains
        cx, cy = self._surface.point_at(k.ref_s)
        _, (ncx, ncy), (tcx, tcy), _, _ = self._surface.frame_at(k.ref_s)
        d = k.ref_n * compliance  # m, depth of x_r below the contour
        ex, ey = cx - d * ncx - k.x, cy - d * ncy - k.y  # x_r − p
        wx, wy = k.ref_t * tcx - k.vx, k.ref_t * tcy - k.vy  # v_r − ṗ
        f_n = K_n * (ex * k.nx + ey * k.ny) + D_n * (wx * k.nx + wy * k.ny)
        f_t = K_t * (ex * k.tx + ey * k.ty) + D_t * (wx * k.tx + wy * k.ty)
        return f_n * k.nx + f_t * k.tx, f_n * k.ny + f_t * k.ty, (), memory
