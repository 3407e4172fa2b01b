"""ChatteringMonitor and accumulate_chattering against hand-computed eq. 4.1."""

import pytest

from systems.chattering import ChatteringMonitor, accumulate_chattering


def _step(system, context):
    """Apply one periodic discrete update to the context."""
    context.SetDiscreteState(system.EvalUniquePeriodicDiscreteUpdate(context))


def _chattering(system, context):
    return list(system.GetOutputPort("chattering").Eval(context))


def test_accumulate_chattering_cumulative():
    # Γ = 2 + |−3 − 1| = 6
    assert accumulate_chattering(2.0, 1.0, -3.0) == pytest.approx(6.0)
    # no change in the signal: Γ unchanged
    assert accumulate_chattering(2.0, 1.5, 1.5) == pytest.approx(2.0)


def test_accumulate_chattering_forgetting():
    # 0.5·2 + |−3 − 1| = 5
    assert accumulate_chattering(2.0, 1.0, -3.0, forgetting=0.5) == pytest.approx(5.0)
    # forgetting 0: only the latest jump, |−3 − 1| = 4
    assert accumulate_chattering(2.0, 1.0, -3.0, forgetting=0.0) == pytest.approx(4.0)


def test_monitor_accumulates_from_zero():
    system = ChatteringMonitor(size=2)
    context = system.CreateDefaultContext()
    signal = system.GetInputPort("signal")
    assert _chattering(system, context) == pytest.approx([0.0, 0.0])

    # first jump from the previous sample 0: Γ = [|1 − 0|, |−2 − 0|] = [1, 2]
    signal.FixValue(context, [1.0, -2.0])
    _step(system, context)
    assert _chattering(system, context) == pytest.approx([1.0, 2.0])

    # Γ = [1 + |4 − 1|, 2 + |−2 − (−2)|] = [4, 2]
    signal.FixValue(context, [4.0, -2.0])
    _step(system, context)
    assert _chattering(system, context) == pytest.approx([4.0, 2.0])

    # Γ = [4 + |−1 − 4|, 2 + |1 − (−2)|] = [9, 5]
    signal.FixValue(context, [-1.0, 1.0])
    _step(system, context)
    assert _chattering(system, context) == pytest.approx([9.0, 5.0])


def test_monitor_forgetting_recursion():
    system = ChatteringMonitor(size=1, forgetting=0.5)
    context = system.CreateDefaultContext()
    signal = system.GetInputPort("signal")
    # Γ_k = 0.5·Γ_{k−1} + |u_k − u_{k−1}|, u = 2, 2, −2, −2 after u_0 = 0:
    # Γ = 2, 0.5·2 + 0 = 1, 0.5·1 + 4 = 4.5, 0.5·4.5 + 0 = 2.25
    expected = [2.0, 1.0, 4.5, 2.25]
    for u, gamma in zip([2.0, 2.0, -2.0, -2.0], expected, strict=True):
        signal.FixValue(context, [u])
        _step(system, context)
        assert _chattering(system, context) == pytest.approx([gamma])


def test_monitor_output_holds_state_between_samples():
    system = ChatteringMonitor(size=2)
    context = system.CreateDefaultContext()
    signal = system.GetInputPort("signal")
    signal.FixValue(context, [1.0, 1.0])
    _step(system, context)
    # a new input without a sample does not reach the output
    signal.FixValue(context, [100.0, -100.0])
    assert _chattering(system, context) == pytest.approx([1.0, 1.0])


def test_monitor_no_direct_feedthrough():
    system = ChatteringMonitor(size=2)
    assert not system.HasDirectFeedthrough(
        system.GetInputPort("signal").get_index(),
        system.GetOutputPort("chattering").get_index(),
    )


def test_monitor_period_and_offset():
    system = ChatteringMonitor(size=2, period=0.004)
    timing = system.GetUniquePeriodicDiscreteUpdateAttribute()
    assert timing.period_sec() == pytest.approx(0.004)
    assert timing.offset_sec() == 0.0


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(size=0), "size"),
        (dict(size=2, period=0.0), "period"),
        (dict(size=2, period=-0.002), "period"),
        (dict(size=2, forgetting=1.5), "forgetting"),
        (dict(size=2, forgetting=-0.1), "forgetting"),
    ],
)
def test_monitor_validation(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ChatteringMonitor(**kwargs)
