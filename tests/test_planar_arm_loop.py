"""The 3-link arm in the loop (docs/model.md §17): gravity compensation, the hybrid's
contact with the arm's k_Pv, the refusal of Coulomb friction on a URDF arm, and the
redundancy: the posture gain leaves the tip force unchanged and the null space at rest."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.typed_yaml import ScenarioError
from contour_tracking.systems.planar_arm import UrdfArm, load_arm

POSE = [0.3, -0.9, -0.6]


def _drift(compensated: bool) -> float:
    """Largest joint drift [rad] over 1 s of the vertical 3-link arm, no contact, its
    motors holding τ = g(q0) (compensated) or off."""
    arm = UrdfArm(path="planar_3link.urdf", plane="vertical")
    builder = DiagramBuilder()
    model = load_arm(arm)
    plant = builder.AddSystem(model.plant)
    g = model.gravity_torque(model.plant.CreateDefaultContext(), POSE)
    motors = builder.AddSystem(ConstantVectorSource(g if compensated else np.zeros(3)))
    builder.Connect(motors.get_output_port(), plant.get_actuation_input_port())
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetPositions(context, POSE)
    simulator.AdvanceTo(1.0)
    return float(np.max(np.abs(plant.GetPositions(context) - POSE)))


def test_vertical_arm_holds_its_pose_with_gravity_compensation_and_drops_without():
    assert _drift(compensated=True) < 1e-9
    assert _drift(compensated=False) > 0.5


@pytest.mark.parametrize("name", ["planar3_line", "planar3_disc_vertical"])
def test_hybrid_keeps_contact_on_the_3link_arm_at_its_closed_form_force(name):
    # k_Pv = 200 (docs/model.md §17.5); Table 3.2.2's 1000 bounces (16.8 N RMS error).
    scenario = load_scenario(name)
    logs = simulate(scenario, build_diagram(scenario)).logs
    F_N, t = logs["F_N"], logs["t"]
    first = int(np.argmax(F_N > 0.0))
    assert np.all(F_N[t >= t[first] + 0.5] > 0.0)  # on the wall from 0.5 s after contact
    # k_If = 0, no friction: F_N = (k_F + k_Pf)/(1 + k_Pf)·ref_n = 3.5/3·10 N.
    np.testing.assert_allclose(F_N[t >= 8.0], 35.0 / 3.0, atol=0.05)


def test_coulomb_friction_on_a_urdf_arm_is_refused_in_one_line():
    with pytest.raises(ScenarioError, match=r"^friction = .*!NoFriction \{\} with arm !UrdfArm"):
        load_scenario("planar3_line", ["friction=!CoulombFrictionParameters {}"])


def _projector(chain, q):
    """(J, J⁺, N = I − J⁺J) at q."""
    J = np.array(chain.tip_and_jacobian(q.tolist())[1])
    pinv = np.linalg.pinv(J)
    return J, pinv, np.eye(len(q)) - pinv @ J


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def test_posture_gain_leaves_the_tip_force_and_the_null_space_motion_bounded():
    """planar3_line with the posture spring K_null = 5 (shipped) and 50 N·m/rad.

    From M q̈ + B q̇ = Jᵀ F_cmd + Nᵀ τ_0 − Jᵀ F_wall (Coriolis dropped: slow motion) and
    J⁺ᵀ Nᵀ = 0, F_wall = F_cmd − J⁺ᵀ (M q̈ + B q̇) at a sample: the posture torque τ_0
    reaches the tip force only through (a) the motion it causes, J⁺ᵀ(M Δq̈ + B Δq̇),
    taken from the two runs' logged q, and (b) the hold, J moving under the held
    Nᵀ Δτ_0 for one period, n·J⁺(q_{k+1})ᵀ N(q_k)ᵀ Δτ_0. The force loop only shrinks
    it (by 1/(1 + k_Pf) in steady state), so the F_N difference's RMS is below the RMS
    of (a) + (b) from 0.5 s after the later first contact (the contact instant itself
    moves, since the free tip feels the pseudo-inverse's null torque: J M⁻¹ Nᵀ ≠ 0).
    Without the projector (τ_0 added as is) the difference is 92 N RMS."""
    runs = {}
    for K in (5.0, 50.0):
        scenario = load_scenario("planar3_line", [f"arm.posture_stiffness={K}"])
        runs[K] = simulate(scenario, build_diagram(scenario)).logs
    a, b = runs[5.0], runs[50.0]
    t, T = a["t"], scenario.controller.period
    model = load_arm(scenario.arm)
    plant, chain, posture = model.plant, model.chain, np.array(scenario.arm.posture)
    context = plant.CreateDefaultContext()
    B = np.diag(
        [
            j.default_damping()
            for j in map(plant.get_joint, plant.GetJointIndices())
            if j.num_positions()
        ]
    )
    surface = scenario.wall.geometry()
    start = max(t[np.argmax(a["F_N"] > 0.0)], t[np.argmax(b["F_N"] > 0.0)]) + 0.5
    window = np.nonzero(t >= start)[0][:-1]
    qa, qb = a["q"], b["q"]
    motion, hold = [], []
    for k in window:
        J, pinv, N = _projector(chain, qa[k])
        normal = np.array(surface.frame(a["x"][k], a["y"][k]).normal)
        dq = qb[k - 1 : k + 2] - qa[k - 1 : k + 2]
        plant.SetPositions(context, qa[k])
        M = plant.CalcMassMatrix(context)
        force = M @ (dq[2] - 2 * dq[1] + dq[0]) / T**2 + B @ (dq[2] - dq[0]) / (2 * T)
        motion.append(normal @ pinv.T @ force)
        next_pinv = _projector(chain, qa[k + 1])[1]
        hold.append(normal @ next_pinv.T @ N.T @ ((50.0 - 5.0) * (posture - qa[k])))
    difference = _rms(b["F_N"][window] - a["F_N"][window])
    bound = _rms(motion) + _rms(hold)
    assert difference < bound < 1e-3  # N: measured 2.4e-4 against 4.2e-4 (hold: 1e-7)
    # The null-space motion: N (q − q_posture) stays within 0.1 rad while the tip moves
    # (0.09 rad at K_null = 5) and comes back to rest at the posture's null projection;
    # with no null-space term (K_null = D_null = 0) it drifts to 0.30 rad and stays.
    for K, logs in runs.items():
        null = [np.linalg.norm(_projector(chain, q)[2] @ (q - posture)) for q in logs["q"][::10]]
        assert max(null) < 0.1 and null[-1] < 1e-5, (K, max(null), null[-1])
