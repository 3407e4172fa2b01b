"""The thesis claims' judgements on synthetic logs whose answers are known by construction."""

import numpy as np
import pytest

from contour_tracking.diagrams.studies.claims import (
    WINDOW_RULES,
    all_claims,
    chapter3_claims,
    chapter4_claims,
    chattering_settling_time,
    window_start,
)

T = np.arange(0.0, 10.0 + 1e-9, 0.002)  # s, 2 ms samples


def synthetic_logs(F_after, e_after, gamma_tau=None):
    """Tool off the wall until t = 0.1 s, then F_N and e_s as given (arrays over T)."""
    contact = T >= 0.1
    F_N = np.where(contact, F_after, 0.0)
    if gamma_tau is None:
        gamma_tau = np.column_stack([np.minimum(T, 0.2) * 100, np.minimum(T, 0.2) * 50])
    return {
        "t": T,
        "F_N": F_N,
        "F_ref": np.full_like(T, 10.0),
        "e_s": np.where(contact, e_after, 0.0),
        "gamma_tau": gamma_tau,
        "k_V": np.ones_like(T),
        "k_F": np.ones_like(T),
        "tau": np.zeros((T.size, 2)),
        "tau_cmd": np.zeros((T.size, 2)),
    }


def by_claim(claims):
    return {c.claim: c for c in claims}


def test_thesis_like_chapter3_run_meets_every_chapter3_claim():
    # F_N swinging over the thesis's 7.8-12.9 N, y error over ±0.01 m, never settling.
    F = 10.35 + 2.55 * np.sin(2 * np.pi * 0.7 * T)
    e = 0.01 * np.sin(2 * np.pi * 0.3 * T)
    claims = by_claim(chapter3_claims(synthetic_logs(F, e)))
    assert all(c.holds for c in claims.values()), [c for c in claims.values() if not c.holds]


def test_flat_chapter3_run_fails_the_band_and_steadiness_claims():
    logs = synthetic_logs(np.full_like(T, 11.6), np.full_like(T, 2e-4))
    claims = by_claim(chapter3_claims(logs))
    assert not claims["the actual normal force varies between 7.8 and 12.9 N"].holds
    assert not claims["the y error varies between −0.01 and 0.01 m"].holds
    assert not claims["steady state cannot be reached"].holds
    assert claims["the control torques are smooth"].holds  # Γ stops growing at 0.2 s


def test_torques_that_keep_chattering_are_not_smooth():
    gamma = np.column_stack([T * 100, T * 50])  # Γ growing all run long
    logs = synthetic_logs(np.full_like(T, 10.0), np.zeros_like(T), gamma)
    assert not by_claim(chapter3_claims(logs))["the control torques are smooth"].holds


def test_chattering_settling_time_is_measured_from_first_contact():
    # Γ rises linearly from contact (0.1 s) to 0.3 s then stays: 95 % is reached at
    # 0.1 + 0.95·0.2 = 0.29 s, i.e. 0.19 s after contact.
    ramp = np.clip((T - 0.1) / 0.2, 0.0, 1.0) * 300.0
    logs = synthetic_logs(np.full_like(T, 10.0), np.zeros_like(T), np.column_stack([ramp, ramp]))
    assert chattering_settling_time(logs, joint=1) == pytest.approx(0.19, abs=0.002)


def test_chapter4_comparison_claims_follow_the_rms_errors():
    constant = synthetic_logs(np.full_like(T, 11.0), np.full_like(T, 1e-3))
    fuzzy = synthetic_logs(np.full_like(T, 10.1), np.full_like(T, 2e-3))
    claims = by_claim(chapter4_claims(fuzzy, constant))
    force = "the normal force error is smaller with fuzzy tuning than with constant gains"
    tangential = "the tangential error is smaller with fuzzy tuning than with constant gains"
    assert claims[force].holds  # 0.1 N < 1 N
    assert not claims[tangential].holds  # 2 mm > 1 mm
    assert claims["the 10 N reference is achieved to a large extent"].holds  # 0.1 < 0.5 N
    assert claims["the y position error goes to steady state after 8 seconds"].holds


def test_a_claims_margin_is_its_distance_from_flipping_as_a_fraction_of_the_threshold():
    # Constant 10.1 N against the 0.5 N bound: RMS error 0.1 N, margin (0.5 − 0.1)/0.5.
    # Fuzzy 0.1 N against constant 1 N: (1 − 0.1)/1. Γ ramping over 0.19 s from contact
    # against the 0.5 s bound: (0.5 − 0.19)/0.5.
    ramp = np.clip((T - 0.1) / 0.2, 0.0, 1.0) * 300.0
    constant = synthetic_logs(np.full_like(T, 11.0), np.full_like(T, 1e-3))
    fuzzy = synthetic_logs(
        np.full_like(T, 10.1), np.full_like(T, 2e-3), np.column_stack([ramp, ramp])
    )
    claims = by_claim(chapter4_claims(fuzzy, constant))
    force = "the normal force error is smaller with fuzzy tuning than with constant gains"
    assert claims["the 10 N reference is achieved to a large extent"].margin == pytest.approx(0.8)
    assert claims[force].margin == pytest.approx(0.9)
    chattering = claims["the elbow chattering at first contact dies before 0.5 seconds"]
    assert chattering.margin == pytest.approx(0.62, abs=0.004)
    # 2 mm against 1 mm: fails by its own size.
    tangential = "the tangential error is smaller with fuzzy tuning than with constant gains"
    assert claims[tangential].margin == pytest.approx(-1.0)


def test_every_claims_margin_is_positive_exactly_where_it_holds():
    thesis_like = synthetic_logs(
        10.35 + 2.55 * np.sin(2 * np.pi * 0.7 * T), 0.01 * np.sin(2 * np.pi * 0.3 * T)
    )
    flat = synthetic_logs(np.full_like(T, 11.6), np.full_like(T, 2e-4))
    chattering = synthetic_logs(
        np.full_like(T, 10.0), np.zeros_like(T), np.column_stack([T * 100, T * 50])
    )
    for constant, fuzzy in ((thesis_like, flat), (flat, thesis_like), (chattering, flat)):
        for rule in (r for _, r in WINDOW_RULES):
            for c in chapter3_claims(constant, rule) + chapter4_claims(fuzzy, constant, rule):
                assert (c.margin > 0) == c.holds, (c.claim, c.margin)


# --- the statistics window's rules ---------------------------------------------------


def bouncing_logs():
    """Touching 0.10-0.13 s and 0.16-0.20 s (too short to count), then from 0.25 s on."""
    F = np.full_like(T, 10.0)
    F[(T < 0.1 - 1e-9) | ((T > 0.13 - 1e-9) & (T < 0.16 - 1e-9))] = 0.0
    F[(T > 0.2 - 1e-9) & (T < 0.25 - 1e-9)] = 0.0
    return synthetic_logs(F, np.zeros_like(T))


def test_each_window_rule_starts_where_its_label_says():
    # First contact at 0.1 s; the bouncing is over at the 0.25 s landing.
    events = {"first contact": 0.1, "bouncing over": 0.25}
    logs = bouncing_logs()
    assert len(WINDOW_RULES) == 5
    for label, rule in WINDOW_RULES:
        base, _, offset = label.partition(" + ")
        expected = events[base] + (float(offset.removesuffix(" s")) if offset else 0.0)
        assert window_start(logs, rule) == pytest.approx(expected, abs=1e-9), label


def test_the_headline_window_starts_0_2_s_after_the_bouncing():
    logs = bouncing_logs()
    assert window_start(logs) == pytest.approx(0.45, abs=1e-9)
    assert window_start(logs, WINDOW_RULES[0][1]) == window_start(logs)


def test_no_window_when_the_tool_never_touches_or_the_bouncing_never_ends():
    never = synthetic_logs(np.zeros_like(T), np.zeros_like(T))
    assert all(window_start(never, rule) is None for _, rule in WINDOW_RULES)
    # From 0.1 s to the end, 10 samples (20 ms) on, 10 off: no contact lasts 0.1 s.
    on = ((np.arange(T.size) - 50) // 10) % 2 == 0
    chatter = synthetic_logs(np.where(on, 10.0, 0.0), np.zeros_like(T))
    starts = {label: window_start(chatter, rule) for label, rule in WINDOW_RULES}
    assert starts[WINDOW_RULES[0][0]] is None and starts["bouncing over"] is None
    assert starts["first contact + 1 s"] == pytest.approx(1.1, abs=1e-9)


# --- all_claims ---------------------------------------------------------------------

THESIS_LIKE = dict(
    F_after=10.35 + 2.55 * np.sin(2 * np.pi * 0.7 * T), e_after=0.01 * np.sin(2 * np.pi * 0.3 * T)
)
TRACKING = dict(F_after=np.full_like(T, 10.1), e_after=np.full_like(T, 2e-4))
# The claims judged over the statistics window (the others: the last 2 s, t ≥ 8 s, or
# the time from first contact).
WINDOWED = {
    "the actual normal force varies between 7.8 and 12.9 N",
    "the y error varies between −0.01 and 0.01 m",
    "the control torques are smooth",
    "the 10 N reference is achieved to a large extent",
    "the normal force error is smaller with fuzzy tuning than with constant gains",
    "the tangential error is smaller with fuzzy tuning than with constant gains",
}


def test_all_claims_is_chapter_3_on_the_constant_run_then_chapter_4_on_the_fuzzy_one():
    constant, fuzzy = synthetic_logs(**THESIS_LIKE), synthetic_logs(**TRACKING)
    claims = all_claims(constant, fuzzy)
    assert [c.chapter for c in claims] == [3, 3, 3, 3, 4, 4, 4, 4, 4]
    assert all(c.holds for c in claims[:4])  # judged on the swinging constant-gain run
    by = by_claim(claims)
    # 0.1 N RMS on the fuzzy run, against about 1.8 N on the constant one.
    assert by["the 10 N reference is achieved to a large extent"].holds
    assert by["the normal force error is smaller with fuzzy tuning than with constant gains"].holds
    assert len(by) == 9


def test_a_claim_whose_window_is_empty_fails_rather_than_crashing():
    constant, fuzzy = synthetic_logs(**THESIS_LIKE), synthetic_logs(**TRACKING)
    # With the headline window every windowed claim holds on these runs ...
    held = {c.claim for c in all_claims(constant, fuzzy) if c.holds}
    assert WINDOWED <= held
    # ... and with a window starting after the end of the run, none does.
    after_the_end = by_claim(all_claims(constant, fuzzy, rule=lambda contact: 20.0))
    assert [name for name in WINDOWED if after_the_end[name].holds] == []
    force_range = after_the_end["the actual normal force varies between 7.8 and 12.9 N"]
    assert force_range.ours == "no samples in the window"


def test_claims_on_a_run_that_never_touches_fail_where_they_need_the_window():
    never = synthetic_logs(np.zeros_like(T), np.zeros_like(T))
    claims = by_claim(all_claims(never, never))
    assert [name for name in WINDOWED if claims[name].holds] == []
