"""Iterative learning feedforward for a repeated task (docs/model.md §16.5): a stored
force correction per arc-length bin, learned between passes.

The references repeat the same stretch of contour back and forth (`references.passes`).
The stretch's [s_0, s_0 + distance] is cut into `bins` bins; each direction of travel
(forward, back: the joints' friction changes sign) keeps a table of corrections
(δf_t, δf_n) [N] per bin. During a pass the correction of the bin under s_ref is
applied as a joint torque, τ_ff = J_Mᵀ·(δf_t·t − δf_n·n) with (n, t) the contour's
frame at the tip (the hybrid controller's convention: f_n pushes into the solid, along
−n), and each sample's errors are summed into their bin. When the pass ends (ref_t
returns to 0), every bin the pass visited learns the P-type update (Arimoto 1984)

    δf_t ← δf_t + L_V·mean(e_V),   δf_n ← δf_n + L_F·mean(e_F)

over its samples, and the sums restart. The errors are the controller's sample k − 1
(its state outputs), filed in the bin of that sample's s_ref.
"""

import copy
import math
from dataclasses import dataclass, field

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
)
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
class IterativeLearningParameters(Checked):
    """P-type iterative learning of a force correction per bin and direction."""

    bins: int = 50  # along the stretch; 1 mm each on the thesis's 5 cm
    # [N·s/m, N/N] (L_V, L_F)
    learning_gains: list[float] = field(default_factory=lambda: [200.0, 0.5])
    # [N·s/m, N/N] (k_V, k_F), as K(0)
    gains: list[float] = field(default_factory=lambda: [1.0, 1.0])

    def errors(self, path: str) -> list[ParameterError]:
        errors = [
            *within(f"{path}.bins", self.bins, 1, 1000, " bins"),
            *pair(f"{path}.learning_gains", self.learning_gains, "(L_V N·s/m, L_F)"),
            *pair(f"{path}.gains", self.gains, "(k_V, k_F)"),
        ]
        if not errors:
            for i, unit in enumerate(("N·s/m", "")):
                errors += non_negative(f"{path}.learning_gains[{i}]", self.learning_gains[i], unit)
        return errors


class IterativeLearning(LeafSystem):
    """Inputs arm_state, tracking_errors, references; outputs feedforward_gains
    (constant) and feedforward_torque (held). State: the two tables, this pass's sums
    and counts, the last sample's bin and direction, τ_ff."""

    def __init__(self, *, arm, surface, start_s: float, distance: float, params, period: float):
        super().__init__()
        self._params = copy.deepcopy(params)
        self._params.validate()
        raise_first(positive("period", period, "s"))
        self._arm, self._surface = arm, surface
        self._s0, self._distance, self._n = start_s, distance, self._params.bins
        n = self._n
        # [tables: 2 directions × n bins × (δf_t, δf_n)] [sums: n × (e_V, e_F)] [counts: n]
        # [bin, direction (+1, −1, 0 at rest)] [τ_ff (2)]
        self._tables, self._sums, self._counts = 0, 4 * n, 6 * n
        self._last, self._torque = 7 * n, 7 * n + 2
        self._arm_state = self.DeclareVectorInputPort("arm_state", 4)
        self._errors = self.DeclareVectorInputPort("tracking_errors", 3)
        self._references = self.DeclareVectorInputPort("references", 3)
        gains = list(self._params.gains)
        self.DeclareVectorOutputPort(
            "feedforward_gains", 2, lambda context, out: out.SetFromVector(gains)
        )
        self._state = self.DeclareDiscreteState(7 * n + 4)
        self.DeclareVectorOutputPort(
            "feedforward_torque",
            2,
            lambda context, out: out.SetFromVector(
                context.get_discrete_state(self._state).get_value()[self._torque :]
            ),
            prerequisites_of_calc={self.xd_ticket()},
        )
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _bin(self, s_ref: float) -> int:
        index = math.floor((s_ref - self._s0) / self._distance * self._n)
        return min(max(index, 0), self._n - 1)

    def _update(self, context, discrete_state):
        n, L_V, L_F = self._n, *self._params.learning_gains
        state = discrete_state.get_mutable_value()
        q1, q2, _, _ = self._arm_state.Eval(context).tolist()
        e_V, e_F, _ = self._errors.Eval(context).tolist()
        _, ref_t, s_ref = self._references.Eval(context).tolist()
        last_bin, last_direction = int(state[self._last]), state[self._last + 1]
        if last_direction != 0.0:  # the controller's last sample was in a pass: file it
            state[self._sums + 2 * last_bin] += e_V
            state[self._sums + 2 * last_bin + 1] += e_F
            state[self._counts + last_bin] += 1.0
        direction = math.copysign(1.0, ref_t) if ref_t != 0.0 else 0.0
        if last_direction != 0.0 and direction != last_direction:  # a pass ended: learn
            table = self._tables + (0 if last_direction > 0 else 2 * n)
            for b in range(n):
                count = state[self._counts + b]
                if count > 0.0:
                    state[table + 2 * b] += L_V * state[self._sums + 2 * b] / count
                    state[table + 2 * b + 1] += L_F * state[self._sums + 2 * b + 1] / count
            state[self._sums : self._last] = 0.0
        here = self._bin(s_ref)
        torque = (0.0, 0.0)
        if direction != 0.0:
            table = self._tables + (0 if direction > 0 else 2 * n)
            f_t, f_n = state[table + 2 * here], state[table + 2 * here + 1]
            (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._arm.l1, self._arm.l2)
            frame = self._surface.frame(x, y)
            (nx, ny), (tx, ty) = frame.normal, frame.tangent
            torque = jacobian_transpose_times(J, f_t * tx - f_n * nx, f_t * ty - f_n * ny)
        state[self._last], state[self._last + 1] = here, direction
        state[self._torque :] = torque
