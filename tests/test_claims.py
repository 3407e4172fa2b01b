"""The thesis claims' judgements on synthetic logs whose answers are known by construction."""

import numpy as np
import pytest

from diagrams.studies.claims import chapter3_claims, chapter4_claims, chattering_settling_time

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
