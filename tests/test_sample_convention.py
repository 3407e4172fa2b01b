"""The controller and the tuner in one diagram, driven by a scripted force for five samples:
every U_PID(k), Γ(k) and K(k) against eq. 3.2.10 and eq. 4.1-4.3 worked out here, and
the gain the controller applies at sample k is K(k), one sample of lag (eq. 4.2)."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from contour_tracking.systems.fuzzy_tuner import (
    FuzzyFeedforwardTuner,
    FuzzyTunerParameters,
    fuzzy_gain_change,
)
from contour_tracking.systems.hybrid_controller import HybridController, HybridControllerParameters
from contour_tracking.systems.port_layout import NamedPorts
from contour_tracking.systems.wall_line import WallLine

L1, L2 = 0.4, 0.28  # m
T = 0.002  # s
Q = (0.3, -1.2)  # rad, held still: e_V = ref_t − 0 = 0, so U_PID_V = 0 and Γ2 = 0
REF_N, REF_S = 10.0, 0.5  # N; m along the wall's tangent (0, 1)
F_SCRIPT = [0.0, 4.0, 12.0, 9.0, 10.5]  # N, F_N measured at samples 0..4
LAMBDA = 1e-4
ALPHA = math.exp(-2.0 * math.pi * 3.0 * T)  # the default 3 Hz low-pass on the difference


def _run():
    """Each sample's controller and tuner state, read between t_k and t_{k+1}."""
    builder = DiagramBuilder()
    controller = builder.AddSystem(
        NamedPorts(
            HybridController(l1=L1, l2=L2, wall=WallLine(), params=HybridControllerParameters())
        )
    )
    tuner = builder.AddSystem(NamedPorts(FuzzyFeedforwardTuner(params=FuzzyTunerParameters())))
    arm = builder.AddSystem(ConstantVectorSource([*Q, 0.0, 0.0]))
    references = builder.AddSystem(ConstantVectorSource([REF_N, 0.0, REF_S]))
    # F(k) from (k − ½)T to (k + ½)T, so the sample at t_k sees exactly F(k), sensed as
    # the force F(k)·n on the tool, n = (−1, 0) the thesis wall's outward normal.
    breaks = [-T / 2 + k * T for k in range(len(F_SCRIPT) + 1)]
    values = np.array([[-f for f in [*F_SCRIPT, F_SCRIPT[-1]]], [0.0] * (len(F_SCRIPT) + 1)])
    force = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(breaks, values)))
    builder.Connect(arm.get_output_port(), controller.GetInputPort("arm_state"))
    builder.Connect(references.get_output_port(), controller.GetInputPort("references"))
    builder.Connect(force.get_output_port(), controller.GetInputPort("force_measured"))
    builder.Connect(controller.GetOutputPort("u_pid"), tuner.GetInputPort("u_pid"))
    builder.Connect(
        controller.GetOutputPort("tracking_errors"), tuner.GetInputPort("tracking_errors")
    )
    builder.Connect(
        tuner.GetOutputPort("feedforward_gains"), controller.GetInputPort("feedforward_gains")
    )
    diagram = builder.Build()
    simulator = Simulator(diagram)
    samples = []
    for k in range(len(F_SCRIPT)):
        simulator.AdvanceTo(k * T + T / 2)  # past the updates at t_k
        context = simulator.get_context()
        c = controller.GetMyContextFromRoot(context)
        u = tuner.GetMyContextFromRoot(context)
        tuner_state = u.get_discrete_state_vector().CopyToVector()
        samples.append(
            {
                "tau": controller.GetOutputPort("joint_torque_command").Eval(c).copy(),
                "u_pid": controller.GetOutputPort("u_pid").Eval(c).copy(),
                "errors": controller.GetOutputPort("tracking_errors").Eval(c).copy(),
                "K": tuner_state[2:4],  # the gains stored at t_k: K(k)
                "gamma_before": tuner_state[0:2],  # Γ(k − 1), stored with K(k)
                "gamma_out": tuner.GetOutputPort("chattering").Eval(u).copy(),  # Γ(k)
            }
        )
    return samples


def _by_hand():
    """U_PID_F(k), Γ1(k), K(k) = (k_V, k_F) from the equations, sample by sample."""
    p = FuzzyTunerParameters()
    e_F = [REF_N - f for f in F_SCRIPT]  # eq. 3.2.8
    tip_y = L1 * math.sin(Q[0]) + L2 * math.sin(Q[0] + Q[1])
    e_s = REF_S - tip_y  # constant: the arm holds still
    u_F, d = [], 0.0
    for k, e in enumerate(e_F):
        # d_k = α·d_{k−1} + (1 − α)(e_k − e_{k−1})/T, 0 at the first sample; k_If = 0
        d = 0.0 if k == 0 else ALPHA * d + (1.0 - ALPHA) * (e - e_F[k - 1]) / T
        u_F.append(2.0 * e + 0.1 * d)  # eq. 3.2.10, k_Pf = 2, k_Df = 0.1
    # eq. 4.1: Γ(0) = 0, Γ(k) = Γ(k−1) + |U(k) − U(k−1)|
    gamma = [0.0]
    for k in range(1, len(u_F)):
        gamma.append(gamma[-1] + abs(u_F[k] - u_F[k - 1]))
    # eq. 4.2: K(0) = 1, K(k) = K(k−1) + λ·ΔK(k−1)·sgn(e(k−1)); Γ2 = 0 for k_V
    k_V, k_F = [1.0], [1.0]
    for k in range(1, len(u_F)):
        dK_F = fuzzy_gain_change(
            abs(e_F[k - 1]), gamma[k - 1], p.force_error_corners, p.gamma_corners, p.rules
        )
        dK_V = fuzzy_gain_change(abs(e_s), 0.0, p.position_error_corners, p.gamma_corners, p.rules)
        k_F.append(k_F[-1] + LAMBDA * dK_F * math.copysign(1.0, e_F[k - 1]))
        k_V.append(k_V[-1] + LAMBDA * dK_V * math.copysign(1.0, e_s))
    return e_F, u_F, gamma, k_V, k_F


def test_every_sample_against_the_equations():
    samples = _run()
    e_F, u_F, gamma, k_V, k_F = _by_hand()
    for k, sample in enumerate(samples):
        assert sample["errors"][1] == pytest.approx(e_F[k], abs=1e-12), k
        assert sample["u_pid"] == pytest.approx([0.0, u_F[k]], abs=1e-9), k
        assert sample["K"] == pytest.approx([k_V[k], k_F[k]], abs=1e-15), k
        assert sample["gamma_out"] == pytest.approx([gamma[k], 0.0], abs=1e-9), k
        if k:
            assert sample["gamma_before"] == pytest.approx([gamma[k - 1], 0.0], abs=1e-9), k
    # The gains really move each sample (the check above is not vacuous): Γ(0) = 0, and
    # the big first error makes rule C fire at sample 1.
    assert k_F[1] - k_F[0] > 5 * LAMBDA
    assert len(set(k_F)) == len(k_F)


def test_the_torque_at_sample_k_uses_K_of_k():
    samples = _run()
    _, u_F, _, k_V, k_F = _by_hand()
    s1, c1 = math.sin(Q[0]), math.cos(Q[0])
    s12, c12 = math.sin(Q[0] + Q[1]), math.cos(Q[0] + Q[1])
    J = np.array([[-L1 * s1 - L2 * s12, -L2 * s12], [L1 * c1 + L2 * c12, L2 * c12]])
    for k, sample in enumerate(samples):
        # eq. 3.2.3 on the thesis wall: the force command along −n = (+1, 0), ref_t = 0.
        f_n = u_F[k] + k_F[k] * REF_N
        assert sample["tau"] == pytest.approx(J.T @ [f_n, 0.0], abs=1e-9), k
        if k:  # K(k − 1) would give a different torque: the lag is exactly one sample
            stale = J.T @ [u_F[k] + k_F[k - 1] * REF_N, 0.0]
            assert np.max(np.abs(sample["tau"] - stale)) > 1e-6, k
    assert k_V[-1] != 1.0  # e_s ≠ 0 moves k_V too (it does not enter τ: ref_t = 0)
