"""Gradient (MIT-rule) tuning of the feedforward gains k_V, k_F: the fuzzy tuner's most
direct peer, the same two knobs under a different rule (docs/model.md §16.1).

K_R·R enters the hybrid controller's force as k_V·ref_t along t and k_F·ref_n into the
wall (eq. 3.2.3), so the sensitivity of each error to its gain is, to first order, the
reference it multiplies: ∂e_V/∂k_V ∝ −ref_t, ∂e_F/∂k_F ∝ −ref_n. The MIT rule
k̇ = −γ·e·∂e/∂k then moves each gain along e·r; normalised by the reference's power
(r² + ε², ε a floor that keeps r = 0 harmless) and scaled by the gain's initial value,
one learning rate γ [1/s] serves both gains:

    k(k) = k(k−1) + γ·T·k(0)·e(k−1)·r(k−1) / (r(k−1)² + ε²),

with (e, r) = (e_V, ref_t) for k_V and (e_F, ref_n) for k_F: the errors the fuzzy tuner
reads (e_V, its "velocity" input: the error the k_V·ref_t term acts on), the controller's
sample k − 1 (its state outputs), and the references of that sample.
"""

import copy
from dataclasses import dataclass, field

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    pair,
    positive,
    raise_first,
)


@dataclass
class GradientTunerParameters(Checked):
    """Normalised MIT-rule tuning of (k_V, k_F) (systems/gradient_tuner.py)."""

    learning_rate: float = 0.5  # γ [1/s]
    # [N·s/m, N/N] (k_V, k_F) at the start
    initial_gains: list[float] = field(default_factory=lambda: [1.0, 1.0])
    # ε of each normalisation: (ref_t [m/s], ref_n [N]), a tenth of the thesis's references
    reference_floor: list[float] = field(default_factory=lambda: [0.001, 1.0])  # [m/s, N]

    def errors(self, path: str) -> list[ParameterError]:
        errors = [
            *non_negative(f"{path}.learning_rate", self.learning_rate, "1/s"),
            *pair(f"{path}.initial_gains", self.initial_gains, "(k_V, k_F)"),
            *pair(f"{path}.reference_floor", self.reference_floor, "(m/s, N)"),
        ]
        if not errors:
            for i, unit in enumerate(("m/s", "N")):
                errors += positive(f"{path}.reference_floor[{i}]", self.reference_floor[i], unit)
        return errors


def gradient_step(gains, initial, errors, references, rate: float, floors, T: float) -> list:
    """The gains after one sample of the normalised MIT rule (module docstring)."""
    return [
        k + rate * T * k0 * e * r / (r * r + eps * eps)
        for k, k0, e, r, eps in zip(gains, initial, errors, references, floors, strict=True)
    ]


class GradientFeedforwardTuner(LeafSystem):
    """Inputs tracking_errors (e_V, e_F, e_s) and references (ref_n, ref_t, s_ref);
    output feedforward_gains (k_V, k_F), its state: the gains of the last update, so the
    controller's sample k uses the gains updated from its sample k − 1 (one sample later
    than the fuzzy tuner's feedthrough, and no loop through the controller)."""

    def __init__(self, *, params: GradientTunerParameters, period: float):
        super().__init__()
        self._params = copy.deepcopy(params)
        self._params.validate()
        raise_first(positive("period", period, "s"))
        self._period = period
        self._errors = self.DeclareVectorInputPort("tracking_errors", 3)
        self._references = self.DeclareVectorInputPort("references", 3)
        self._gains = self.DeclareDiscreteState(list(self._params.initial_gains))
        self.DeclareStateOutputPort("feedforward_gains", self._gains)
        # Offset one period: the first update sees the controller's sample 0.
        self.DeclarePeriodicDiscreteUpdateEvent(period, period, self._update)

    def _update(self, context, state):
        p = self._params
        e_V, e_F, _ = self._errors.Eval(context)
        ref_n, ref_t, _ = self._references.Eval(context)
        gains = context.get_discrete_state(self._gains).get_value()
        state.set_value(
            self._gains,
            gradient_step(
                gains,
                p.initial_gains,
                (e_V, e_F),
                (ref_t, ref_n),
                p.learning_rate,
                p.reference_floor,
                self._period,
            ),
        )
