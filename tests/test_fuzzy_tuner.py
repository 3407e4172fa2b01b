"""FuzzyFeedforwardTuner and its fuzzy logic against hand-computed eq. 4.1-4.3."""

import pytest

from contour_tracking.diagrams.build import build_diagram
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.fuzzy_tuner import (
    STATE_LAYOUT,
    ForgettingChattering,
    FuzzyFeedforwardTuner,
    FuzzyRules,
    FuzzyTunerParameters,
    MembershipCorners,
    fuzzy_gain_change,
    mu_big,
    mu_small,
)
from contour_tracking.systems.port_layout import Layout, NamedPorts

E_CORNERS = MembershipCorners(0.1, 1.0)  # Table 4.3, E_Small, E_Big
GAMMA_CORNERS = MembershipCorners(3.0, 200.0)  # Table 4.3, Γ_Small, Γ_Big
RULES = FuzzyRules()  # Table 4.2: A = 1, B = 0, C = 10, D = 3
LAMBDA = 1e-4  # λ of eq. 4.2


def _dK(abs_error, gamma, rules=RULES):
    return fuzzy_gain_change(abs_error, gamma, E_CORNERS, GAMMA_CORNERS, rules)


def _make(params=None):
    """A tuner and its context after its update at t_0, when the controller had taken no
    sample yet: the inputs presented next are the controller's sample 0."""
    system = NamedPorts(FuzzyFeedforwardTuner(params=params or FuzzyTunerParameters()))
    context = system.CreateDefaultContext()
    _present(system, context, [0.0, 0.0], [0.0, 0.0, 0.0])
    return system, context


def _present(system, context, u_pid, errors):
    """Put the controller's sample j on the inputs, as they are at t_{j+1}; return the
    outputs there, (K(j+1), Γ(j)), then apply the tuner's update at t_{j+1}."""
    system.GetInputPort("u_pid").FixValue(context, u_pid)
    system.GetInputPort("tracking_errors").FixValue(context, errors)
    seen = _gains(system, context), _gamma(system, context)
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))
    return seen


def _gains(system, context):
    """[k_V, k_F]"""
    return list(system.GetOutputPort("feedforward_gains").Eval(context))


def _gamma(system, context):
    """[Γ1, Γ2]"""
    return list(system.GetOutputPort("chattering").Eval(context))


# --- memberships (figures 4.1-4.2) ---


@pytest.mark.parametrize(
    "x, small",
    [
        (0.0, 1.0),  # below E_Small
        (0.1, 1.0),  # at E_Small
        (0.55, 0.5),  # midway: (1 − 0.55)/(1 − 0.1) = 0.5
        (0.775, 0.25),  # (1 − 0.775)/0.9 = 0.25
        (1.0, 0.0),  # at E_Big
        (50.0, 0.0),  # far beyond E_Big
    ],
)
def test_error_memberships(x, small):
    assert mu_small(x, E_CORNERS) == pytest.approx(small)
    assert mu_big(x, E_CORNERS) == pytest.approx(1.0 - small)


@pytest.mark.parametrize(
    "gamma, small",
    [
        (0.0, 1.0),
        (3.0, 1.0),  # at Γ_Small
        (101.5, 0.5),  # (200 − 101.5)/(200 − 3) = 0.5
        (200.0, 0.0),  # at Γ_Big
        (1e6, 0.0),
    ],
)
def test_gamma_memberships(gamma, small):
    assert mu_small(gamma, GAMMA_CORNERS) == pytest.approx(small)
    assert mu_big(gamma, GAMMA_CORNERS) == pytest.approx(1.0 - small)


# --- ΔK of eq. 4.3 ---


@pytest.mark.parametrize(
    "abs_error, gamma, dK",
    [
        (0.1, 3.0, 1.0),  # rule A alone
        (0.05, 0.0, 1.0),  # rule A alone, inside the corners
        (0.1, 200.0, 0.0),  # rule B alone
        (1.0, 3.0, 10.0),  # rule C alone
        (1.0, 200.0, 3.0),  # rule D alone
        (0.0, 1e6, 0.0),  # far: small E, huge Γ -> B
        (100.0, 0.0, 10.0),  # far: huge E, no Γ -> C
        (100.0, 1e6, 3.0),  # far in both -> D
    ],
)
def test_gain_change_at_corners(abs_error, gamma, dK):
    assert _dK(abs_error, gamma) == pytest.approx(dK)


def test_gain_change_midpoint():
    # μ_SE = μ_BE = 0.5 (|e| = 0.55), μ_SΓ = μ_BΓ = 0.5 (Γ = 101.5): each weight 0.25,
    # ΔK = 0.25·(1 + 0 + 10 + 3) = 3.5
    assert _dK(0.55, 101.5) == pytest.approx(3.5)


def test_gain_change_asymmetric_interior():
    # |e| = 0.325: μ_SE = (1 − 0.325)/0.9 = 0.75, μ_BE = 0.25
    # Γ = 150.75: μ_SΓ = (200 − 150.75)/197 = 0.25, μ_BΓ = 0.75
    # weights A = 0.75·0.25, B = 0.75·0.75, C = 0.25·0.25, D = 0.25·0.75
    # ΔK = 0.1875·1 + 0.5625·0 + 0.0625·10 + 0.1875·3 = 1.375
    # (E and Γ swapped would give 6.375)
    assert _dK(0.325, 150.75) == pytest.approx(1.375)


def test_gain_change_includes_rule_b():
    # rule B alone with a non-zero strength: ΔK = 2
    assert _dK(0.1, 200.0, FuzzyRules(dK_SB=2.0)) == pytest.approx(2.0)
    # midpoint: 0.25·(1 + 2 + 10 + 3) = 4
    assert _dK(0.55, 101.5, FuzzyRules(dK_SB=2.0)) == pytest.approx(4.0)


# --- the system ---


def test_initial_outputs():
    system = NamedPorts(
        FuzzyFeedforwardTuner(params=FuzzyTunerParameters(initial_gains=[1.5, 0.7]))
    )
    context = system.CreateDefaultContext()
    # Before t_0's update the inputs are no sample: K(0) = initial gains, Γ = 0, whatever
    # the inputs say.
    system.GetInputPort("u_pid").FixValue(context, [50.0, -20.0])
    system.GetInputPort("tracking_errors").FixValue(context, [1.0, 5.0, 2.0])
    assert _gains(system, context) == pytest.approx([1.5, 0.7])
    assert _gamma(system, context) == pytest.approx([0.0, 0.0])
    system, context = _make()
    assert _gains(system, context) == pytest.approx([1.0, 1.0])  # figure 4.8


def test_period_and_offset():
    system, _ = _make()
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing.period_sec() == pytest.approx(0.002)
    assert timing.offset_sec() == 0.0


def test_switching_the_controller_on_is_not_chattering():
    system, context = _make()
    # Sample 0 has no previous sample: Γ(0) = 0 however large U_PID(0) is.
    _, gamma = _present(system, context, [300.0, 20.0], [0.0, 0.0, 0.0])
    assert gamma == pytest.approx([0.0, 0.0])
    # Sample 1 counts the change from sample 0 only: |25 − 20| = 5, |290 − 300| = 10.
    _, gamma = _present(system, context, [290.0, 25.0], [0.0, 0.0, 0.0])
    assert gamma == pytest.approx([5.0, 10.0])


def test_gamma_accumulates():
    system, context = _make()
    errors = [0.0, 0.0, 0.0]
    # u_pid = [U_PID_V, U_PID_F]; Γ1 sums |ΔU_PID_F|, Γ2 sums |ΔU_PID_V|, Γ(0) = 0.
    # U_F: −1, −1, 3, 0 -> Γ1 = 0, 0, 4, 4 + 3 = 7
    # U_V:  2,  5, 5, 1 -> Γ2 = 0, 3, 3, 3 + 4 = 7
    u_pids = [[2.0, -1.0], [5.0, -1.0], [5.0, 3.0], [1.0, 0.0]]
    expected = [[0.0, 0.0], [0.0, 3.0], [4.0, 3.0], [7.0, 7.0]]
    for u_pid, gamma in zip(u_pids, expected, strict=True):
        assert _present(system, context, u_pid, errors)[1] == pytest.approx(gamma)
    # zero errors: sgn(0) = 0, the gains never moved
    assert _gains(system, context) == pytest.approx([1.0, 1.0])


def test_gamma_forgetting():
    system, context = _make(FuzzyTunerParameters(chattering=ForgettingChattering(0.5)))
    # Γ1(j) = 0.5·Γ1(j−1) + |ΔU_F|, U_F = 4, 4, 0, 0: Γ1 = 0, 0, 4, 2
    # U_V = 0 throughout: Γ2 = 0
    for U_F, gamma_1 in zip([4.0, 4.0, 0.0, 0.0], [0.0, 0.0, 4.0, 2.0], strict=True):
        gamma = _present(system, context, [0.0, U_F], [0.0, 0.0, 0.0])[1]
        assert gamma == pytest.approx([gamma_1, 0.0])


def test_update_stores_what_the_outputs_showed():
    system, context = _make()
    _present(system, context, [3.0, 1.0], [0.0, 0.5, -0.2])
    gains, gamma = _present(system, context, [9.0, 4.0], [0.0, -2.0, 0.3])
    state = context.get_discrete_state_vector().CopyToVector()
    # [Γ1, Γ2, k_V, k_F, U_PID_V, U_PID_F, samples seen]
    assert list(state[:4]) == gamma + gains
    assert list(state[4:]) == [9.0, 4.0, 2.0]


# Sign logic of eq. 4.2, with U_PID = 0 so Γ stays 0 (small Γ) unless stated.
# errors = [e_V, e_F, e_s]; e_V is not used by the tuner.


@pytest.mark.parametrize(
    "e_s, k_V",
    [
        (0.05, 1.0 + LAMBDA * 1.0),  # small positive error, rule A: +λ·1
        (2.0, 1.0 + LAMBDA * 10.0),  # big positive error, rule C: +λ·10
        (-2.0, 1.0 - LAMBDA * 10.0),  # big negative error, rule C: −λ·10
        (-0.05, 1.0 - LAMBDA * 1.0),  # small negative error, rule A: −λ·1
        (0.0, 1.0),  # zero error: sgn(0) = 0
    ],
)
def test_k_V_follows_sign_of_position_error(e_s, k_V):
    system, context = _make()
    gains, _ = _present(system, context, [0.0, 0.0], [0.3, 0.0, e_s])
    assert gains == pytest.approx([k_V, 1.0], rel=0, abs=1e-12)


@pytest.mark.parametrize(
    "e_F, k_F",
    [
        (0.05, 1.0 + LAMBDA * 1.0),  # rule A
        (2.0, 1.0 + LAMBDA * 10.0),  # rule C
        (-2.0, 1.0 - LAMBDA * 10.0),
        (-0.05, 1.0 - LAMBDA * 1.0),
        (0.0, 1.0),
    ],
)
def test_k_F_follows_sign_of_force_error(e_F, k_F):
    system, context = _make()
    gains, _ = _present(system, context, [0.0, 0.0], [0.3, e_F, 0.0])
    assert gains == pytest.approx([1.0, k_F], rel=0, abs=1e-12)


def test_gain_changes_accumulate_over_samples():
    system, context = _make()
    # |e_F| = 0.5: μ_SE = (1 − 0.5)/0.9 = 5/9, μ_BE = 4/9; Γ1 = 0:
    # ΔK = 5/9·1 + 4/9·10 = 5 per sample; after samples 0, 1, 2: K(3) = 1 + 3·λ·5
    for _ in range(3):
        gains, _ = _present(system, context, [0.0, 0.0], [0.0, 0.5, 0.0])
    assert gains == pytest.approx([1.0, 1.0 + 3 * LAMBDA * 5.0], abs=1e-12)


def test_rule_b_dead_zone_for_k_V_uses_the_same_samples_gamma():
    system, context = _make()
    _present(system, context, [0.0, 0.0], [0.0, 0.0, 0.0])  # sample 0: nothing moves
    # Sample 1: U_PID_V jumps 0 -> 300, so Γ2(1) = 300 ≥ Γ_Big and the small
    # e_s(1) = 0.05 is rule B (ΔK = 0): K(2) keeps k_V = 1 (Γ2(0) = 0 would give rule A,
    # 1 + λ). U_PID_F = 0 keeps Γ1 = 0, so e_F = 0.05 is rule A for k_F: 1 + λ.
    gains, gamma = _present(system, context, [300.0, 0.0], [0.0, 0.05, 0.05])
    assert gamma == pytest.approx([0.0, 300.0])
    assert gains == pytest.approx([1.0, 1.0 + LAMBDA], abs=1e-12)
    # stays in the dead zone while U_PID holds (Γ2 stays 300), for either sign
    gains, _ = _present(system, context, [300.0, 0.0], [0.0, 0.0, -0.05])
    assert gains[0] == pytest.approx(1.0, abs=1e-12)


def test_rule_b_dead_zone_for_k_F():
    system, context = _make()
    _present(system, context, [0.0, 0.0], [0.0, 0.0, 0.0])
    # U_PID_F jumps to −250: Γ1 = 250, rule B for e_F = −0.08; Γ2 = 0, rule A for e_s:
    # k_V = 1 + λ, k_F = 1
    gains, gamma = _present(system, context, [0.0, -250.0], [0.0, -0.08, 0.08])
    assert gamma == pytest.approx([250.0, 0.0])
    assert gains == pytest.approx([1.0 + LAMBDA, 1.0], abs=1e-12)


def test_rule_d_big_error_big_chattering():
    system, context = _make()
    _present(system, context, [0.0, 0.0], [0.0, 0.0, 0.0])
    # Γ1 = |500 − 0| = 500, |e_F| = 3: rule D, ΔK = 3, negative error: k_F = 1 − 3λ.
    # Γ2 = 0, e_s = 0: k_V holds.
    gains, _ = _present(system, context, [0.0, 500.0], [0.0, -3.0, 0.0])
    assert gains == pytest.approx([1.0, 1.0 - 3 * LAMBDA], abs=1e-12)


def test_velocity_error_can_tune_k_V():
    # The other reading of the thesis: k_V from e_V (m/s), big E above 0.5 m/s here.
    params = FuzzyTunerParameters(
        velocity_gain_error="velocity", velocity_error_corners=MembershipCorners(0.05, 0.5)
    )
    system, context = _make(params)
    # e_V = −0.6 m/s: big E, small Γ, rule C: k_V = 1 − 10λ; e_s = +2 m is ignored.
    gains, _ = _present(system, context, [0.0, 0.0], [-0.6, 0.0, 2.0])
    assert gains == pytest.approx([1.0 - 10 * LAMBDA, 1.0], abs=1e-12)


def test_separate_error_corners():
    # e_s corners (0.01, 0.1) m: |e_s| = 0.1 is big E, rule C; the force corners still
    # take |e_F| = 0.1 as small E, rule A.
    params = FuzzyTunerParameters(position_error_corners=MembershipCorners(0.01, 0.1))
    system, context = _make(params)
    gains, _ = _present(system, context, [0.0, 0.0], [0.0, 0.1, 0.1])
    assert gains == pytest.approx([1.0 + LAMBDA * 10.0, 1.0 + LAMBDA * 1.0], abs=1e-12)


def test_outputs_feed_through_from_the_controllers_latest_sample():
    # K(k) needs e(k−1) and Γ(k−1), which reach the tuner at t_k on its inputs.
    system, _ = _make()
    for input_name in ("u_pid", "tracking_errors"):
        for output_name in ("feedforward_gains", "chattering"):
            assert system.HasDirectFeedthrough(
                system.GetInputPort(input_name).get_index(),
                system.GetOutputPort(output_name).get_index(),
            ), (input_name, output_name)


# --- validation ---


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(learning_rate=-1e-4), "learning_rate"),
        (dict(chattering=ForgettingChattering(1.01)), r"chattering\.factor"),
        (dict(chattering=ForgettingChattering(-0.5)), r"chattering\.factor"),
        (dict(initial_gains=[1.0]), "initial_gains"),
        (dict(velocity_gain_error="speed"), "velocity_gain_error"),
    ],
)
def test_parameter_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        FuzzyFeedforwardTuner(params=FuzzyTunerParameters(**kwargs))


def test_the_period_comes_from_the_controller():
    # One period, controller.period: the tuner takes it from build, and refuses 0.
    with pytest.raises(ValueError, match="period"):
        FuzzyFeedforwardTuner(params=FuzzyTunerParameters(), period=0.0)
    built = build_diagram(load_scenario("thesis_ch4", ["controller.period=0.004"]))
    tuner = built.diagram.GetSubsystemByName("feedforward")
    assert tuner.GetUniquePeriodicDiscreteUpdateAttribute().period_sec() == 0.004


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (
            dict(gamma_corners=MembershipCorners(1.0, 1.0)),
            r"gamma_corners\.small = 1\.0: must be < FuzzyTunerParameters\.gamma_corners\.big",
        ),
        (
            dict(force_error_corners=MembershipCorners(1.0, 0.1)),
            r"force_error_corners\.small = 1\.0: must be < .*force_error_corners\.big = 0\.1",
        ),
        (
            dict(position_error_corners=MembershipCorners(200.0, 3.0)),
            r"position_error_corners\.small = 200\.0: must be < .*position_error_corners\.big",
        ),
        (dict(rules=FuzzyRules(dK_BS=-10.0)), r"rules\.dK_BS"),
    ],
)
def test_corner_and_rule_validation(kwargs, message):
    with pytest.raises(ValueError, match=message):
        FuzzyFeedforwardTuner(params=FuzzyTunerParameters(**kwargs))


def test_tuner_keeps_its_own_copy_of_the_parameters():
    params = FuzzyTunerParameters()
    system = NamedPorts(FuzzyFeedforwardTuner(params=params))
    params.initial_gains[0] = 5.0
    context = system.CreateDefaultContext()
    assert system.GetOutputPort("feedforward_gains").Eval(context)[0] == 1.0


def test_the_logged_gains_and_gamma_come_from_the_tuners_state_layout(monkeypatch):
    # build splits the logged tuner_state by STATE_LAYOUT, not by offsets of its own:
    # with the entries in another order, the logged rows move with them.
    from contour_tracking.diagrams import build

    before = build_diagram(load_scenario("thesis_ch4")).layout
    shuffled = Layout(tuple(reversed(STATE_LAYOUT.entries)))
    monkeypatch.setattr(build, "STATE_LAYOUT", shuffled)
    after = build_diagram(load_scenario("thesis_ch4")).layout
    for name, entry in (("gains", "feedforward_gains"), ("gamma", "chattering")):
        moved = shuffled.slice(entry).start - STATE_LAYOUT.slice(entry).start
        assert after[name].rows.start - before[name].rows.start == moved != 0
        assert (
            after[name].rows.stop - after[name].rows.start
            == shuffled.slice(entry).stop - shuffled.slice(entry).start
        )
