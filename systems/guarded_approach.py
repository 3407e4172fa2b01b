"""The guarded approach (docs/model.md §18): how the tool reaches the wall, for any controller.

`GuardedController(controller, ...)` wraps any System that keeps the controller contract
(systems/controller_contract.py), the built-ins and user plug-ins alike, in a Diagram
that keeps the same contract. It adds three systems beside the controller:

- "approach_supervisor", a LeafSystem sampled every `period` with the controller: the
  phase (0 approach, 1 in contact), the handover weight w, the approach law's normal
  push f_app and, from the sample's kinematics, g = J_Mᵀn and h = J_M⁻¹n;
- "approach_references", in C++: the controller's ref_n is (1 − w)·F_s + w·ref_n, F_s
  the sensor's reading along the normal; ref_t and s_ref pass unchanged;
- "approach_torque", in C++: the controller's torque with its push into the wall,
  f_c = −h·τ_c, replaced by (1 − w)·f_app + w·f_c:
  τ = τ_c + (1 − w)·(f_c − f_app)·g.

Approach (phase 0): f_app = k_a·(δ_sp − δ) + b_a·((1 − w)·v − δ̇), a PD on the
penetration δ whose set-point δ_sp moves into the wall at `speed` v (velocity control
with an integral); the damping's speed reference fades with w, so once the wall has
stopped the tool the law does not push b_a·v more. The controller's own law acts along
the tangent all the time, so the tangential reference is held by it. Contact (phase 1)
begins at the sample whose sensed normal force passes `contact_force`; it ends when the
force stays below it longer than `loss_time`, and the approach begins again from the
tip's depth there. w moves towards the phase (1 in contact, 0 in approach) by
T/ramp_time a sample, from the previous sample's phase, so it is 0 at the switch sample:
the torque is continuous across the switch (bumpless), both ways, and the force
reference ramps from the measured force to ref_n over ramp_time. While w < 1 the
approach law's damping b_a on δ̇ is active damping of the first compression.

Initialisation of the controller at the switch: it runs through the approach with
ref_n = F_s (e_F = 0), so its force integrators and filters hold what a zero force
error gives them (the hybrid's ∫e_F and d_F ≈ 0, the admittance's and parallel's ∫e_F =
0, the impedance's reference point on the contour); its tangential integrators and
filters have run on the true tangential errors.
"""

from dataclasses import dataclass

from pydrake import symbolic
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Multiplexer

from contour_tracking.systems.contour import ContourGeometry
from contour_tracking.systems.kinematics import tool_tip_position_and_jacobian, tool_tip_velocity
from contour_tracking.systems.parameter_checks import (
    Checked,
    ParameterError,
    non_negative,
    positive,
)
from contour_tracking.systems.wall_contact import law_system

PHASES = ("approach", "contact")
# The supervisor's state, in this order.
STATE = ("phase", "w", "depth_setpoint", "time_lost", "g1", "g2", "h1", "h2", "f_app", "started")


@dataclass
class NoApproach(Checked):
    """No approach phase: the controller's law from t = 0 (the thesis's; no system added)."""

    def errors(self, path: str) -> list[ParameterError]:
        return []  # no fields


@dataclass
class GuardedApproach(Checked):
    """Move along the wall's normal at `speed` until the sensed force passes
    `contact_force`, then hand over to the controller (docs/model.md §18)."""

    speed: float = 0.005  # m/s, v: approach speed along −n
    contact_force: float = 1.0  # N, sensed normal force that begins contact
    loss_time: float = 0.05  # s, below contact_force this long: back to the approach
    ramp_time: float = 0.2  # s, handover from the approach law to the controller's
    stiffness: float = 2000.0  # N/m, k_a on δ_sp − δ
    damping: float = 2000.0  # N·s/m, b_a on v − δ̇ (velocity control, contact damping)

    def errors(self, path: str) -> list[ParameterError]:
        return [
            *positive(f"{path}.speed", self.speed, "m/s"),
            *positive(f"{path}.contact_force", self.contact_force, "N"),
            *non_negative(f"{path}.loss_time", self.loss_time, "s"),
            *positive(f"{path}.ramp_time", self.ramp_time, "s"),
            *non_negative(f"{path}.stiffness", self.stiffness, "N/m"),
            *positive(f"{path}.damping", self.damping, "N·s/m"),
        ]


class ApproachSupervisor(LeafSystem):
    """The phase, the handover weight and the approach law, sampled every `period`.

    Inputs: arm_state (q1, q2, q̇1, q̇2), normal_force_measured F_s [N]. Output
    approach_state: STATE, held (no direct feedthrough); `started` is 1.0 once a sample
    has been taken (δ_sp then starts at the tip's depth).
    """

    def __init__(self, *, l1, l2, surface: ContourGeometry, params: GuardedApproach, period):
        super().__init__()
        params.validate()
        self._l1, self._l2, self._surface, self._p, self._T = l1, l2, surface, params, period
        self._state_input = self.DeclareVectorInputPort("arm_state", 4)
        self._force_input = self.DeclareVectorInputPort("normal_force_measured", 1)
        state = self.DeclareDiscreteState(len(STATE))
        self.DeclareStateOutputPort("approach_state", state)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, discrete_state):
        p, T = self._p, self._T
        q1, q2, v1, v2 = self._state_input.Eval(context).tolist()
        (F_s,) = self._force_input.Eval(context).tolist()
        state = discrete_state.get_mutable_value()
        phase, w, depth_sp, lost, *_, started = state.tolist()
        (x, y), J = tool_tip_position_and_jacobian(q1, q2, self._l1, self._l2)
        vx, vy = tool_tip_velocity(J, v1, v2)
        frame = self._surface.frame(x, y)
        depth, (nx, ny) = float(frame.penetration), frame.normal
        depth_rate = -(vx * nx + vy * ny)
        if started < 0.5:
            depth_sp = depth
        # w follows the previous sample's phase: 0 at the switch sample (bumpless).
        step = T / p.ramp_time
        w = min(1.0, w + step) if phase > 0.5 else max(0.0, w - step)
        if phase < 0.5:
            depth_sp += p.speed * T
            if F_s > p.contact_force:
                phase, lost = 1.0, 0.0
        elif F_s > p.contact_force:
            lost = 0.0
        else:
            lost += T
            if lost > p.loss_time + 1e-12:
                phase, lost, depth_sp = 0.0, 0.0, depth
        # The damping's speed reference fades with the handover, (1 − w)·v: at rest
        # against the wall the law then pushes k_a·(δ_sp − δ), not b_a·v more
        # (docs/model.md §18.2).
        f_app = p.stiffness * (depth_sp - depth) + p.damping * ((1.0 - w) * p.speed - depth_rate)
        (J00, J01), (J10, J11) = J
        det = J00 * J11 - J01 * J10
        g1, g2 = J00 * nx + J10 * ny, J01 * nx + J11 * ny  # J_Mᵀ n
        h1, h2 = (J11 * nx - J01 * ny) / det, (-J10 * nx + J00 * ny) / det  # J_M⁻¹ n
        state[:] = (phase, w, depth_sp, lost, g1, g2, h1, h2, f_app, 1.0)


def _mix_systems():
    """The two C++ mixers: (references, F_s, approach_state) → the controller's
    references; (τ_c, approach_state) → τ."""
    n = len(STATE)
    refs_in = symbolic.MakeVectorContinuousVariable(4 + n, "refs_force_state")
    ref_n, ref_t, s_ref, F_s, *sv = (symbolic.Expression(v) for v in refs_in)
    w = sv[STATE.index("w")]
    references = law_system(
        "approach_references", refs_in, [(1.0 - w) * F_s + w * ref_n, ref_t, s_ref]
    )
    tau_in = symbolic.MakeVectorContinuousVariable(2 + n, "torque_state")
    tau1, tau2, *sv = (symbolic.Expression(v) for v in tau_in)
    at = {name: sv[i] for i, name in enumerate(STATE)}
    f_c = -(at["h1"] * tau1 + at["h2"] * tau2)
    gap = (1.0 - at["w"]) * (f_c - at["f_app"])
    torque = law_system("approach_torque", tau_in, [tau1 + gap * at["g1"], tau2 + gap * at["g2"]])
    return references, torque


class GuardedController(Diagram):
    """`controller` behind a guarded approach (the module's docstring): the contract's
    ports of `controller` (normal_force_measured always), its outputs, and
    approach_state (STATE, held)."""

    def __init__(self, controller, *, l1, l2, surface, params: GuardedApproach, period):
        super().__init__()
        builder = DiagramBuilder()
        inner = builder.AddNamedSystem("law", controller)
        supervisor = builder.AddNamedSystem(
            "approach_supervisor",
            ApproachSupervisor(l1=l1, l2=l2, surface=surface, params=params, period=period),
        )
        references, torque = _mix_systems()
        references = builder.AddNamedSystem("approach_references", references)
        torque = builder.AddNamedSystem("approach_torque", torque)
        n = len(STATE)
        refs_in = builder.AddNamedSystem("approach_references_in", Multiplexer([3, 1, n]))
        tau_in = builder.AddNamedSystem("approach_torque_in", Multiplexer([2, n]))
        state = supervisor.GetOutputPort("approach_state")

        builder.ExportInput(supervisor.GetInputPort("arm_state"), "arm_state")
        builder.ExportInput(
            supervisor.GetInputPort("normal_force_measured"), "normal_force_measured"
        )
        builder.ConnectInput("normal_force_measured", refs_in.get_input_port(1))
        builder.ExportInput(refs_in.get_input_port(0), "references")
        builder.Connect(state, refs_in.get_input_port(2))
        builder.Connect(refs_in.get_output_port(), references.get_input_port())
        builder.Connect(state, tau_in.get_input_port(1))
        builder.Connect(tau_in.get_output_port(), torque.get_input_port())
        for i in range(inner.num_input_ports()):
            port = inner.get_input_port(i)
            name = port.get_name()
            if name == "references":
                builder.Connect(references.get_output_port(), port)
            elif name in ("arm_state", "normal_force_measured"):
                builder.ConnectInput(name, port)
            else:
                builder.ExportInput(port, name)
        for i in range(inner.num_output_ports()):
            port = inner.get_output_port(i)
            if port.get_name() == "joint_torque_command":
                builder.Connect(port, tau_in.get_input_port(0))
            else:
                builder.ExportOutput(port, port.get_name())
        builder.ExportOutput(torque.get_output_port(), "joint_torque_command")
        builder.ExportOutput(state, "approach_state")
        builder.BuildInto(self)
