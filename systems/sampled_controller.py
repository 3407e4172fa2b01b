"""What the baseline force controllers share: the contract's ports, the sample, the hold.

A SampledController (systems/controller_contract.py) reads arm_state, force_measured and
references every `period` from t = 0, forms one Sample (tip p, ṗ, the task frame
(n̂, t̂, s) from systems/task_frame.py, F_N = F·n̂ and the errors), asks its subclass's
`_law` for the Cartesian force F_cmd it applies on the tool, and holds τ = J_Mᵀ F_cmd
(saturated at torque_limits) until the next sample (zero-order hold). Each law's file
holds only its parameters and its law: systems/impedance_controller.py,
systems/admittance_controller.py, systems/parallel_controller.py.
"""

import copy
from typing import NamedTuple

from pydrake.systems.framework import LeafSystem

from contour_tracking.systems.contour import ContourGeometry, as_surface
from contour_tracking.systems.controller_contract import stacked_inputs
from contour_tracking.systems.kinematics import (
    jacobian_transpose_times,
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from contour_tracking.systems.parameter_checks import ParameterError, positive, torque_limits
from contour_tracking.systems.port_layout import STACKED_INPUT, STACKED_STATE, Layout
from contour_tracking.systems.task_frame import EstimatedFrame, TaskFrame
from contour_tracking.systems.wall_line import WallLine


class Sample(NamedTuple):
    """One controller sample k: what every law reads (floats)."""

    x: float  # m, tool tip p
    y: float
    vx: float  # m/s, ṗ = J_M q̇
    vy: float
    nx: float  # n̂, the frame's outward normal (out of the solid)
    ny: float
    tx: float  # t̂, n̂ turned clockwise
    ty: float
    s: float  # m, arc length of the tip along the contour (ŝ when estimated)
    ref_n: float  # N, normal force reference
    ref_t: float  # m/s, tangential speed reference
    ref_s: float  # m, s_ref
    F_N: float  # N, F·n̂
    e_V: float  # m/s, ref_t − t̂·ṗ
    e_F: float  # N, ref_n − F_N
    e_s: float  # m, s_ref − s
    has_previous: bool  # False at the first sample of a context


def sampling_errors(path: str, params, needs_contour: tuple[str, str] | None = None) -> list:
    """The errors of the fields every baseline's parameters share: period > 0, the task
    frame's own, and torque_limits; with needs_contour = (law, why), the refusal of an
    estimated frame for a law that needs the contour model."""
    errors = [
        *positive(f"{path}.period", params.period, "s"),
        *params.frame.errors(f"{path}.frame"),
    ]
    if needs_contour is not None and isinstance(params.frame, EstimatedFrame):
        law, why = needs_contour
        note = f" ({law} needs the known contour: {why}; an estimated frame has no contour)"
        errors.append(ParameterError(f"{path}.frame", "!EstimatedFrame", "!KnownFrame", note=note))
    return [*errors, *torque_limits(f"{path}.torque_limits", params.torque_limits)]


class SampledController(LeafSystem):
    """Base of the baseline controllers: ports, state, sample, saturation, hold.

    One stacked input and one discrete state vector, as `input_layout` and
    `state_layout` say; in a diagram it sits inside NamedPorts (systems/port_layout.py),
    whose ports carry these names. Inputs: arm_state (q1, q2, q̇1, q̇2) [rad, rad/s];
    force_measured, the sensed contact force F on the tool [N], world frame; references
    (ref_n [N], ref_t [m/s], s_ref [m]). Outputs, slices of the state (no direct
    feedthrough): joint_torque_command τ [N·m], tracking_errors (e_V [m/s], e_F [N],
    e_s [m]) of the latest sample, and with an estimated frame `task_frame` (n̂_x, n̂_y,
    θ, ŝ) as the hybrid controller has. The state's `memory` is the law's
    `memory_size` values, then has_previous, 1.0 once a sample has been taken: a flag in
    the state rather than an initialization event keeps it right for any Context,
    including ones stepped by hand.

    Subclasses set `params` (a dataclass with period, frame, torque_limits) and implement
    `_law(sample, memory) -> (f_x, f_y, memory)`: F_cmd [N] in the world frame and the
    law's new memory (a list of `memory_size` floats), named `memory_names` in
    `state_layout` (default memory[i]).
    """

    def __init__(
        self,
        *,
        l1: float,
        l2: float,
        wall: ContourGeometry | WallLine,
        params,
        memory_size: int,
        memory_names: tuple[str, ...] = (),
    ):
        super().__init__()
        params.validate()
        self._l1, self._l2 = l1, l2
        self._params = copy.deepcopy(params)  # immune to later edits of the caller's
        self._surface = as_surface(wall)
        self._limits = None if params.torque_limits is None else tuple(params.torque_limits)
        self._memory_size = memory_size
        self._frame = TaskFrame(params.frame, self._surface, params.period)

        self.input_layout = stacked_inputs("arm_state", "force_measured", "references")
        # The order _update unpacks and stores.
        self.state_layout = Layout(
            (
                ("joint_torque_command", 2),
                ("tracking_errors", 3),
                ("memory", memory_size + 1),  # the law's memory, then has_previous
                *self._frame.state_entries,
            ),
            labels=(
                (
                    "memory",
                    (
                        *(memory_names or [f"memory[{i}]" for i in range(memory_size)]),
                        "has_previous",
                    ),
                ),
            ),
        )
        shown = tuple(name for name in self.state_layout.names if name != "memory")
        self.split_outputs = {STACKED_STATE: (self.state_layout, shown)}
        self._inputs = self.DeclareVectorInputPort(STACKED_INPUT, self.input_layout.size)
        state = self.DeclareDiscreteState(self.state_layout.size)
        self.DeclareStateOutputPort(STACKED_STATE, state)
        # Offset 0: the first sample is at t = 0; τ is held until the next (ZOH).
        self.DeclarePeriodicDiscreteUpdateEvent(params.period, 0.0, self._update)

    @property
    def params(self):
        """A copy of the parameters the controller was built with."""
        return copy.deepcopy(self._params)

    def _law(self, k: Sample, memory: list[float]) -> tuple[float, float, list[float]]:
        raise NotImplementedError

    def _update(self, context, discrete_state):
        # Python floats throughout, one Eval and one state view, as the hybrid
        # controller's update: it runs every sample, 5 000 times in a 10 s run.
        q1, q2, v1, v2, Fx, Fy, ref_n, ref_t, ref_s = self._inputs.Eval(context).tolist()
        # Drake fills discrete_state with the state before the update (sample k − 1's).
        state = discrete_state.get_mutable_value()
        values = state.tolist()
        memory_end = 5 + self._memory_size
        memory, has_previous = values[5:memory_end], values[memory_end] > 0.5
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._l1, self._l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        (nx, ny), (tx, ty), s, frame = self._frame.sample(
            values[memory_end + 1 :], has_previous, ref_s, x, y, Fx, Fy, vx, vy
        )
        F_N = Fx * nx + Fy * ny  # the measured force along the frame's normal
        e_V = ref_t - (tx * vx + ty * vy)
        e_F = ref_n - F_N
        e_s = ref_s - s
        k = Sample(
            x, y, vx, vy, nx, ny, tx, ty, s, ref_n, ref_t, ref_s, F_N, e_V, e_F, e_s, has_previous
        )
        f_x, f_y, memory = self._law(k, memory)

        tau1, tau2 = jacobian_transpose_times(J, f_x, f_y)  # τ = J_Mᵀ F_cmd
        if self._limits is not None:
            lim1, lim2 = self._limits
            tau1 = min(max(tau1, -lim1), lim1)
            tau2 = min(max(tau2, -lim2), lim2)

        state[:] = (tau1, tau2, e_V, e_F, e_s, *memory, 1.0, *frame)
