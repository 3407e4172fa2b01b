"""Friction feedforward, the fuzzy tuner's peers that remove the joints' friction
directly (docs/model.md §16.2–16.3): from a friction model, and adapted online.

- FrictionModelFeedforward: τ_ff = s·(F_c·tanh(q̇/v_s) + B·q̇) each sample, with the
  arm's Coulomb levels F_c and viscous B (the scenario's own: the true parameters, an
  upper bound no real system reaches) scaled by `scale` (0.5 or 1.5: a model 50 % off).
- AdaptiveFriction: τ_ff,i = F̂_c,i·φ_i, φ_i = tanh(q̇_i/v_s), each Coulomb level
  adapted from the momentum observer's disturbance estimate d = r − J_Mᵀ·F_s
  (systems/disturbance_observer.py), which the friction alone makes −F_c·φ (the
  observer's τ includes τ_ff, so d does not depend on the compensation):

      F̂_c,i(k) = F̂_c,i(k−1) + γ·T·(−d_i(k) − F̂_c,i(k−1)·φ_i(k))·φ_i(k),

  the gradient step on V = ½·(F_c,i − F̂_c,i)², which falls at every step while
  0 < γ·T·φ² < 2 (so γ < 2/T), with d tracking the friction faster than the estimate
  moves (γ ≪ K_O = 2π·observer bandwidth): the two time scales the law assumes. The
  estimate converges where the joint moves (φ ≠ 0) and holds where it stands still.
"""

import copy
import math
from dataclasses import dataclass, field

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.disturbance_observer import MomentumObserverFeedforward
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    pair,
    positive,
    raise_first,
    within,
)


@dataclass
class FrictionModelParameters(Checked):
    """Model-based friction feedforward (systems/friction_feedforward.py): the
    scenario's joint friction and viscous damping times `scale`; K_R stays `gains`."""

    scale: float = 1.0  # [–] s = 1: the true parameters, 0.5 or 1.5 a model 50 % off
    # [N·s/m, N/N] (k_V, k_F), as K(0)
    gains: list[float] = field(default_factory=lambda: [1.0, 1.0])

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *non_negative(f"{path}.scale", self.scale),
            *pair(f"{path}.gains", self.gains, "(k_V, k_F)"),
        ]


def friction_torque(Fc, B, velocity_scale: float, velocities) -> list[float]:
    """F_c·tanh(q̇/v_s) + B·q̇ per joint [N·m] (docs/model.md §4)."""
    return [
        fc * math.tanh(v / velocity_scale) + b * v
        for fc, b, v in zip(Fc, B, velocities, strict=True)
    ]


class FrictionModelFeedforward(LeafSystem):
    """Input arm_state; outputs feedforward_gains (constant) and feedforward_torque, the
    model's friction at the sampled joint speeds, held between samples."""

    def __init__(self, *, Fc, B, velocity_scale: float, params, period: float):
        super().__init__()
        self._params = copy.deepcopy(params)
        self._params.validate()
        raise_first(positive("period", period, "s"))
        s = self._params.scale
        self._Fc, self._B, self._vs = [s * f for f in Fc], [s * b for b in B], velocity_scale
        self._state_in = self.DeclareVectorInputPort("arm_state", 4)
        gains = list(self._params.gains)
        self.DeclareVectorOutputPort(
            "feedforward_gains", 2, lambda context, out: out.SetFromVector(gains)
        )
        self._torque = self.DeclareDiscreteState(2)
        self.DeclareStateOutputPort("feedforward_torque", self._torque)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, state):
        velocities = self._state_in.Eval(context)[2:]
        state.set_value(self._torque, friction_torque(self._Fc, self._B, self._vs, velocities))


@dataclass
class AdaptiveFrictionParameters(Checked):
    """Adaptive Coulomb-friction compensation (systems/friction_feedforward.py)."""

    adaptation_rate: float = 20.0  # γ [1/s]; stable for γ·T < 2, assumed ≪ 2π·bandwidth
    bandwidth: float = 10.0  # Hz, the momentum observer's (systems/disturbance_observer.py)
    initial_levels: list[float] = field(default_factory=lambda: [0.0, 0.0])  # F̂_c [N·m]
    velocity_scale: float = 1e-3  # v_s [rad/s] of the regressor tanh(q̇/v_s)
    # [N·s/m, N/N] (k_V, k_F), as K(0)
    gains: list[float] = field(default_factory=lambda: [1.0, 1.0])

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *within(
                f"{path}.adaptation_rate",
                self.adaptation_rate,
                0.0,
                250.0,
                " 1/s (the step is stable for γ·T < 2; 250/s keeps γ·T <= 1 up to T = 4 ms)",
            ),
            *positive(f"{path}.bandwidth", self.bandwidth, "Hz"),
            *pair(f"{path}.initial_levels", self.initial_levels, "(F̂_c1, F̂_c2) in N·m"),
            *positive(f"{path}.velocity_scale", self.velocity_scale, "rad/s"),
            *pair(f"{path}.gains", self.gains, "(k_V, k_F)"),
        ]


class AdaptiveFriction(MomentumObserverFeedforward):
    """The observer's state, then (F̂_c1, F̂_c2): see the module docstring."""

    def __init__(self, *, arm, params: AdaptiveFrictionParameters, period: float):
        params = copy.deepcopy(params)
        params.validate()
        self._rate, self._vs, self._period = (
            params.adaptation_rate,
            params.velocity_scale,
            period,
        )
        super().__init__(
            arm=arm,
            bandwidth=params.bandwidth,
            gains=params.gains,
            period=period,
            extra_state=params.initial_levels,
        )

    def _compensation(self, r, wall, velocity, levels):
        step = self._rate * self._period
        new_levels, torque = [], []
        for r_i, wall_i, v_i, level in zip(r, wall, velocity, levels, strict=True):
            phi = math.tanh(v_i / self._vs)
            level += step * (-(r_i - wall_i) - level * phi) * phi
            new_levels.append(level)
            torque.append(level * phi)
        return torque, new_levels
