"""The controller's task frame (n̂, t̂) at each sample (docs/model.md §7): known from the contour
model, or estimated from measurements only.

The estimate is an angle θ of n̂ = (cos θ, sin θ), t̂ = (sin θ, −cos θ) (n̂ turned
clockwise). Three pitfalls shape it:
- the thesis's approach normal (−1, 0) sits on atan2's ±180° cut, so each measured angle
  is unwrapped to within π of the current estimate before the low-pass;
- a force threshold well above the sensor's noise keeps noise before contact from making
  a frame (an exact zero force never makes one);
- the velocity direction is taken only in sliding contact (velocity mostly along t̂, not
  along n̂ as on the approach), above a minimum speed, and when it turns by less than a
  gate per sample.
"""

import math
from dataclasses import dataclass, field

from contour_tracking.systems.contour import ContourGeometry, LineGeometry
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    one_of,
    pair,
    positive,
)

SOURCES = ("force", "velocity")


@dataclass
class KnownFrame(Checked):
    """n̂, t̂ of the contour model at the measured tip (the wall's own frame)."""

    def errors(self, path: str) -> list[ParameterError]:
        return []  # no fields


@dataclass
class EstimatedFrame(Checked):
    """n̂ from the measured force, or t̂ from the measured tip velocity (docs/model.md §7.2)."""

    source: str = "force"  # [–] "force": n̂ = F/|F|; "velocity": t̂ = ṗ/|ṗ|
    force_threshold: float = 3.0  # N: |F| below it is no contact (0.5 N noise: not 1 N)
    assumed_friction: float = 0.0  # [–] μ̂: F is tilted by atan μ̂ against the motion
    friction_velocity_scale: float = 1e-3  # m/s, v_s of the friction law assumed with μ̂
    min_speed: float = 0.005  # m/s, below it the velocity gives no direction
    max_turn: float = 0.05  # rad, the most the velocity's direction may turn in a sample
    cutoff: float = 5.0  # Hz, first-order low-pass on the unwrapped angle
    # [–] n̂ before contact
    approach_normal: list[float] = field(default_factory=lambda: [-1.0, 0.0])

    def errors(self, path: str) -> list[ParameterError]:
        errors = [
            *one_of(f"{path}.source", self.source, SOURCES),
            *positive(f"{path}.force_threshold", self.force_threshold, "N"),
            *non_negative(f"{path}.assumed_friction", self.assumed_friction),
            *positive(f"{path}.friction_velocity_scale", self.friction_velocity_scale, "m/s"),
            *positive(f"{path}.min_speed", self.min_speed, "m/s"),
            *positive(f"{path}.max_turn", self.max_turn, "rad"),
            *positive(f"{path}.cutoff", self.cutoff, "Hz"),
            *pair(f"{path}.approach_normal", self.approach_normal, "(n_x, n_y)"),
        ]
        if not errors and math.hypot(*self.approach_normal) == 0.0:
            errors.append(
                ParameterError(f"{path}.approach_normal", self.approach_normal, "non-zero")
            )
        return errors


def _wrap(angle: float) -> float:
    """The angle in (−π, π]."""
    return math.atan2(math.sin(angle), math.cos(angle))


class FrameEstimator:
    """One sample of the estimated frame: θ_k from θ_{k−1} and the measurements."""

    def __init__(self, params: EstimatedFrame, period: float):
        params.validate()
        self.params = params
        self.alpha = math.exp(-2.0 * math.pi * params.cutoff * period)  # the low-pass's pole
        self.initial = math.atan2(params.approach_normal[1], params.approach_normal[0])

    def step(self, theta: float, Fx: float, Fy: float, vx: float, vy: float) -> float:
        """θ_k [rad, unwrapped]: θ_{k−1} moved toward this sample's measured angle, or
        held when the sample gives none."""
        p = self.params
        if not math.hypot(Fx, Fy) >= p.force_threshold:  # no contact (0 or noise)
            return theta
        n_x, n_y = math.cos(theta), math.sin(theta)
        v_t = vx * n_y - vy * n_x  # along t̂ = (n_y, −n_x)
        if p.source == "force":
            # F = F_N·(n − μ·tanh(v_t/v_s)·t) (the wall's friction law, docs/model.md §5.3): its
            # angle is θ + atan(μ·tanh(v_t/v_s)); at rest there is no tilt to undo.
            slip = math.tanh(v_t / p.friction_velocity_scale)
            measured = math.atan2(Fy, Fx) - math.atan(p.assumed_friction * slip)
        else:
            v_n = vx * n_x + vy * n_y
            if math.hypot(vx, vy) < p.min_speed or abs(v_n) >= abs(v_t):
                return theta  # too slow, or moving along n̂ (the approach), not sliding
            measured = math.atan2(vx, -vy) if v_t > 0.0 else math.atan2(-vx, vy)
            if abs(_wrap(measured - theta)) > p.max_turn:
                return theta  # a jump, not a turn of the contour
        measured = theta + _wrap(measured - theta)  # unwrapped: within π of θ
        return self.alpha * theta + (1.0 - self.alpha) * measured


class TaskFrame:
    """A controller's task frame each sample: (n̂, t̂) and the arc length s it reports.

    Known: the contour's frame at the measured tip. Estimated: θ from FrameEstimator and
    ŝ integrated from ṗ·t̂ (rectangle rule), kept in the controller's state as the
    entry `task_frame` (n̂_x, n̂_y, θ [rad, unwrapped], ŝ [m]) that `state_entries`
    adds to its layout, also one of its outputs. Every controller that needs a frame
    takes it from here.
    """

    def __init__(self, frame: KnownFrame | EstimatedFrame, surface: ContourGeometry, period):
        self.surface, self.period = surface, period
        self.estimator = (
            FrameEstimator(frame, period) if isinstance(frame, EstimatedFrame) else None
        )
        # A straight wall's known frame is constant and s = t·p: computed here without
        # building its ContourFrame takes 0.18 µs a sample instead of 1.1 µs (of ~6 µs).
        straight = self.estimator is None and isinstance(surface, LineGeometry)
        self.line = (surface.line.outward_normal, surface.line.tangent) if straight else None

    @property
    def state_entries(self) -> tuple[tuple[str, int], ...]:
        """The frame's part of the controller's state layout (systems/port_layout.py):
        nothing for a known frame."""
        return () if self.estimator is None else (("task_frame", 4),)

    def sample(self, frame_state, has_previous, ref_s, x, y, Fx, Fy, vx, vy):
        """((n_x, n_y), (t_x, t_y), s, frame_state) of this sample: frame_state is the
        `task_frame` entry before it and after it (empty for a known frame). At the first
        sample θ is the approach normal's and ŝ the reference's (the references start at
        the tip's s)."""
        if self.line is not None:  # known and straight: LineGeometry.frame's (n, t, s)
            normal, (tx, ty) = self.line
            return normal, (tx, ty), tx * x + ty * y, ()
        if self.estimator is None:  # known: the contour's frame at the measured tip
            _, normal, tangent, _, s = self.surface.frame(x, y)
            return normal, tangent, s, ()
        if not has_previous:
            theta, s = self.estimator.step(self.estimator.initial, Fx, Fy, vx, vy), ref_s
        else:
            _, _, theta, s = frame_state
            theta = self.estimator.step(theta, Fx, Fy, vx, vy)
            s += self.period * (vx * math.sin(theta) - vy * math.cos(theta))
        nx, ny = math.cos(theta), math.sin(theta)
        return (nx, ny), (ny, -nx), s, (nx, ny, theta, s)  # t̂: n̂ turned clockwise
