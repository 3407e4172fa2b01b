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
    tool_tip_position_and_jacobian,
    tool_tip_velocity,
)
from contour_tracking.systems.parameter_checks import ParameterError, positive, torque_limits
from contour_tracking.systems.planar_arm import ArmLaw, UrdfArm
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
    previous: tuple[float, float, float]  # (e_V, e_F, e_s) of sample k − 1 (0 at the first)
    extra: tuple[float, ...]  # the values of the subclass's `extra_inputs`, in order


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
    """Base of every built-in controller: ports, state, sample, saturation, hold.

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
    `_law(sample, memory) -> (f_x, f_y, outputs, memory)`: F_cmd [N] in the world frame,
    the values of their `law_outputs` (state entries shown as outputs between
    joint_torque_command and tracking_errors, e.g. the hybrid controller's u_pid) and the
    law's new memory (a list of `memory_size` floats), named `memory_names` in
    `state_layout` (default memory[i]). `extra_inputs` names inputs stacked after
    references (e.g. feedforward_gains), read into Sample.extra.
    """

    def __init__(
        self,
        *,
        l1: float | None = None,
        l2: float | None = None,
        wall: ContourGeometry | WallLine,
        params,
        memory_size: int,
        extra_inputs: tuple[str, ...] = (),
        law_outputs: tuple[tuple[str, int], ...] = (),
        arm: UrdfArm | None = None,
        memory_names: tuple[str, ...] = (),
    ):
        super().__init__()
        params.validate()
        self._l1, self._l2 = l1, l2
        self._params = copy.deepcopy(params)  # immune to later edits of the caller's
        self._surface = as_surface(wall)
        self._limits = None if params.torque_limits is None else tuple(params.torque_limits)
        self._memory_size = memory_size
        # None: the thesis SCARA's closed form (l1, l2); else any planar arm (docs/model.md §17).
        self._arm = None if arm is None else ArmLaw(arm, params.torque_limits)
        n = 2 if arm is None else self._arm.n
        # State offsets: τ (n), the law's outputs, tracking_errors (3), memory.
        self._errors_start = n + sum(size for _, size in law_outputs)
        self._frame = TaskFrame(params.frame, self._surface, params.period)

        self.input_layout = stacked_inputs(
            "arm_state", "force_measured", "references", *extra_inputs, joints=n
        )
        # The order _update unpacks and stores.
        self.state_layout = Layout(
            (
                ("joint_torque_command", n),
                *law_outputs,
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

    def _law(
        self, k: Sample, memory: list[float]
    ) -> tuple[float, float, tuple[float, ...], list[float]]:
        raise NotImplementedError

    def _update(self, context, discrete_state):
        # Runs every sample (5 000 times in a thesis run): Python floats, one Eval of
        # the stacked input, one view of the state and one call, the law's. The thesis
        # SCARA takes its closed form inline (docs/model.md §3.3); any other planar arm
        # its chain, null-space term and gravity (docs/model.md §17.2).
        arm = self._arm
        inputs = self._inputs.Eval(context).tolist()
        if arm is None:
            q1, q2, v1, v2, Fx, Fy, ref_n, ref_t, ref_s, *extra = inputs
            (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._l1, self._l2)
            vx, vy = tool_tip_velocity(J, v1, v2)
        else:
            n = arm.n
            q, v = inputs[:n], inputs[n : 2 * n]
            Fx, Fy, ref_n, ref_t, ref_s, *extra = inputs[2 * n :]
            (x, y), J = arm.chain.tip_and_jacobian(q)
            vx, vy = arm.velocity(J, v)
        # Drake fills discrete_state with the state before the update, sample k − 1's
        # (LeafSystem::DispatchDiscreteVariableUpdateHandler), so it is read from there.
        state = discrete_state.get_mutable_value()
        values = state.tolist()
        memory_start = self._errors_start + 3
        memory_end = memory_start + self._memory_size
        memory, has_previous = values[memory_start:memory_end], values[memory_end] > 0.5
        (nx, ny), (tx, ty), s, frame = self._frame.sample(
            values[memory_end + 1 :], has_previous, ref_s, x, y, Fx, Fy, vx, vy
        )
        F_N = Fx * nx + Fy * ny  # the measured force along the frame's normal
        e_V = ref_t - (tx * vx + ty * vy)
        e_F = ref_n - F_N
        e_s = ref_s - s
        previous = tuple(values[self._errors_start : memory_start])
        k = Sample(
            *(x, y, vx, vy, nx, ny, tx, ty, s, ref_n, ref_t, ref_s, F_N, e_V, e_F, e_s),
            *(has_previous, previous, tuple(extra)),
        )
        f_x, f_y, outputs, memory = self._law(k, memory)

        if arm is None:  # τ = J_Mᵀ F_cmd
            tau = [J[0][0] * f_x + J[1][0] * f_y, J[0][1] * f_x + J[1][1] * f_y]
            if self._limits is not None:
                lim1, lim2 = self._limits
                tau = [min(max(tau[0], -lim1), lim1), min(max(tau[1], -lim2), lim2)]
        else:
            tau = arm.torque(J, q, v, f_x, f_y)
        state[:] = (*tau, *outputs, e_V, e_F, e_s, *memory, 1.0, *frame)
