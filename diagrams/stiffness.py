"""The scenario's fastest time constants: what makes the integrator crawl.

An error-controlled explicit integrator takes steps no longer than about the fastest
time constant of the loop. Each field below sets one, estimated at the start pose with
the tool's effective mass m (the smallest eigenvalue of the task-space inertia
(J·M⁻¹·Jᵀ)⁻¹, 1.09 kg for the thesis arm) or the joints' own inertias M_ii (eq. 3.1.2):

- wall.k_wall: √(m/k_wall), the tool bouncing on the wall's spring;
- wall.k_b_wall: m/k_b_wall, the wall's damper;
- wall.friction_coefficient: m·v_s/(μ·F_max), the contact friction's slope μ·F_N/v_s
  at the largest force reference;
- arm.B1, arm.B2 and friction.Fc1, Fc2: M_ii/(B_i + Fc_i/v_s), each joint's viscous
  friction and the slope of its smoothed Coulomb friction (a URDF arm: its joints'
  damping, from the plant's mass matrix at the start pose).

validation.py refuses a time constant below its minimum step; the progress watchdog
(build.py) names the smallest when a run crawls all the same.
"""

import math
from dataclasses import dataclass

import numpy as np

from contour_tracking.systems.analytic_arm import mass_matrix
from contour_tracking.systems.joint_friction import CoulombFrictionParameters
from contour_tracking.systems.kinematics import inverse_kinematics, tool_tip_jacobian
from contour_tracking.systems.planar_arm import UrdfArm, load_arm, start_pose
from contour_tracking.systems.references import ForceRamp, ForceSine, ForceStep


def largest_force_reference(references) -> float:
    """The largest ref_n [N] of the references."""
    profile, level = references.force_profile, references.normal_force
    if isinstance(profile, ForceSine):
        return level + profile.amplitude
    if isinstance(profile, ForceStep | ForceRamp):
        return max(level, profile.value)
    return level


@dataclass(frozen=True)
class TimeConstant:
    """One field's time constant `tau` [s] (`formula`, its terms' values) and `limit`,
    the field's largest value whose time constant is still `min_step`."""

    path: str
    value: float
    tau: float
    formula: str
    limit: float
    unit: str


def time_constants(scenario, min_step: float) -> list[TimeConstant]:
    """Each field above's time constant, fastest first; the scenario's other fields in
    range (the start within reach)."""
    wall = scenario.wall
    inertia, jacobian, damping = _arm_at_start(scenario)
    mobility = jacobian @ np.linalg.solve(inertia, jacobian.T)
    m = 1.0 / float(np.linalg.eigvalsh(mobility)[-1])  # the tool's lightest direction
    mass = f"m = {m:.3g} kg"
    found = []
    if wall.k_wall > 0.0:
        tau, limit = math.sqrt(m / wall.k_wall), m / min_step**2
        found.append(
            TimeConstant("wall.k_wall", wall.k_wall, tau, f"√(m/k_wall), {mass}", limit, "N/m")
        )
    if wall.k_b_wall > 0.0:
        tau, limit = m / wall.k_b_wall, m / min_step
        what = f"m/k_b_wall, {mass}"
        found.append(TimeConstant("wall.k_b_wall", wall.k_b_wall, tau, what, limit, "N·s/m"))
    mu, force = wall.friction_coefficient, largest_force_reference(scenario.references)
    if mu > 0.0 and force > 0.0:
        slope = m * wall.friction_velocity_scale / force  # tau = slope/μ
        what = f"m·v_s/(μ·F_max), {mass}, F_max = {force:.3g} N"
        found.append(
            TimeConstant("wall.friction_coefficient", mu, slope / mu, what, slope / min_step, "")
        )
    friction = scenario.friction
    coulomb = isinstance(friction, CoulombFrictionParameters)
    for i, (b, b_path) in enumerate(damping):
        fc = getattr(friction, f"Fc{i + 1}") if coulomb else 0.0
        scale = friction.velocity_scale if coulomb else 1.0
        if b + fc / scale <= 0.0:
            continue
        inertia_ii = float(inertia[i, i])
        tau = inertia_ii / (b + fc / scale)
        j = i + 1
        what = f"M_{j}{j}/(B{j} + Fc{j}/v_s), M_{j}{j} = {inertia_ii:.3g} kg·m²"
        if fc / scale > b:  # the field named: the larger of the two terms
            limit = (inertia_ii / min_step - b) * scale
            found.append(TimeConstant(f"friction.Fc{i + 1}", fc, tau, what, limit, "N·m"))
        else:
            limit = inertia_ii / min_step - fc / scale
            found.append(TimeConstant(b_path, b, tau, what, limit, "N·m·s/rad"))
    return sorted(found, key=lambda entry: entry.tau)


def _arm_at_start(scenario):
    """(M, J_M, [(B_i, its field)]) at the start pose: the SCARA's closed form (eq.
    3.1.2), or a URDF arm's plant, chain and joint damping."""
    arm, start = scenario.arm, scenario.start
    if not isinstance(arm, UrdfArm):
        q1, q2 = inverse_kinematics(*start.tip, arm.l1, arm.l2, start.elbow_sign)
        inertia = np.array(mass_matrix(arm, q2))
        jacobian = np.array(tool_tip_jacobian(q1, q2, arm.l1, arm.l2))
        return inertia, jacobian, [(arm.B1, "arm.B1"), (arm.B2, "arm.B2")]
    model = load_arm(arm)
    q = start_pose(arm, model.chain, start.tip, start.elbow_sign)
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q)
    inertia = model.plant.CalcMassMatrix(context)
    jacobian = np.array(model.chain.tip_and_jacobian(list(q))[1], dtype=float)
    joints = [model.plant.GetJointByName(name) for name in model.chain.joint_names]
    damping = [
        (float(j.default_damping()), f"arm.path (joint {j.name()}'s damping)") for j in joints
    ]
    return inertia, jacobian, damping
