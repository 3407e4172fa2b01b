"""Admittance (position-based explicit force) control, sampled every `period`.

An outer force PI moves a position reference along the contour's normal; an inner
Cartesian PD position loop makes the tool follow it. The force integral removes the
static force error whatever the wall's stiffness.

At first contact behind a guarded approach (systems/guarded_approach.py, docs/model.md
§18.2): the active damping is the approach law's b_a on the penetration rate while the
handover weight w < 1, and the force reference ramps from the measured force to ref_n
over ramp_time; its ∫e_F is 0 at the switch (ref_n = F_s before it, e_F = 0), so the
shift Δ starts at 0.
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
class AdmittanceControllerParameters(Checked):
    """Gains of the admittance law (AdmittanceController's equations)."""

    # Starting values, stable and in contact on thesis_ch3 and circle_convex
    # (tests/test_baseline_controllers.py); a later tuning command chooses the
    # benchmark's gains.
    stiffness: float = 5000.0  # K_p, N/m, inner position loop
    damping: float = 150.0  # K_d, N·s/m, inner position loop
    force_proportional: float = 1e-4  # k_P, m/N, outer force loop
    force_integral: float = 1e-3  # k_I, m/(N·s), outer force loop
    period: float = 0.002  # s, sampling period T
    # Only the known contour: the position reference lies on the contour model.
    frame: KnownFrame | EstimatedFrame = field(default_factory=KnownFrame)
    # N·m, (base, elbow) saturation; None applies no saturation.
    torque_limits: list[float] | None = None

    def loop_gains(self):
        """(C_F, C_x, C_t) of s, the law linearised (docs/model.md §12.2): the force PI
        through the inner position loop's stiffness."""
        return (
            lambda s: self.stiffness * (self.force_proportional + self.force_integral / s),
            lambda s: self.stiffness + self.damping * s,
            lambda s: self.stiffness + self.damping * s,
        )

    def errors(self, path: str) -> list[ParameterError]:
        gain = " (a negative gain is positive feedback)"
        return [
            *non_negative(f"{path}.stiffness", self.stiffness, "N/m", gain),
            *non_negative(f"{path}.damping", self.damping, "N·s/m", gain),
            *non_negative(f"{path}.force_proportional", self.force_proportional, "m/N", gain),
            *non_negative(f"{path}.force_integral", self.force_integral, "m/(N·s)", gain),
            *sampling_errors(
                path,
                self,
                needs_contour=(
                    "admittance control",
                    "its position reference x_r = c(s_ref) − Δ·n_c lies on the contour model",
                ),
            ),
        ]


class AdmittanceController(SampledController):
    """Position-based explicit force (admittance) control: a force PI outside a
    Cartesian PD position loop.

    .. pydrake_system::
        name: AdmittanceController
        input_ports:
        - arm_state
        - force_measured
        - references
        output_ports:
        - joint_torque_command
        - tracking_errors

    Each sample k, with p the tip, ṗ its velocity, e_F = ref_n − F·n and T the period:

        Δ_k = k_P·e_F + k_I·Σ_{j≤k} e_F,j·T                  (outer force PI) [m]
        x_r = c(s_ref) − Δ_k·n_c,   v_r = ref_t·t_c
        F_cmd = K_p·(x_r − p) + K_d·(v_r − ṗ),   τ = J_Mᵀ F_cmd   (inner PD)

    c(s_ref), n_c, t_c: the contour point at s_ref and its normal and tangent; the sum is
    the backward rectangle (sample k included), kept in the memory state. At rest the
    integral makes F_N = ref_n: Δ settles at δ + ref_n/K_p (δ = ref_n/k_wall the wall's
    penetration). F_N = F·n and the errors are those of every sampled controller
    (systems/sampled_controller.py); the known frame only.
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        wall: ContourGeometry | WallLine,
        params: AdmittanceControllerParameters,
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
        self._gains = (p.stiffness, p.damping, p.force_proportional, p.force_integral, p.period)

    def _law(self, k: Sample, memory: list[float]) -> tuple[float, float, tuple, list[float]]:
        K_p, K_d, k_P, k_I, T = self._gains
        (I_F,) = memory
        I_F += T * k.e_F  # Σ e_F·T [N·s]
        shift = k_P * k.e_F + k_I * I_F  # Δ_k [m], into the solid
        cx, cy = self._surface.point_at(k.ref_s)
        _, (ncx, ncy), (tcx, tcy), _, _ = self._surface.frame_at(k.ref_s)
        f_x = K_p * (cx - shift * ncx - k.x) + K_d * (k.ref_t * tcx - k.vx)
        f_y = K_p * (cy - shift * ncy - k.y) + K_d * (k.ref_t * tcy - k.vy)
        return f_x, f_y, (), [I_F]
