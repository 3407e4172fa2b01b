"""Identification from a log (diagrams/identification.py, docs/model.md §20)."""

import math
import re

import numpy as np
import pytest

from contour_tracking.diagrams import identification as idf
from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.systems.analytic_arm import coriolis_times_velocity, mass_matrix
from contour_tracking.systems.kinematics import inverse_kinematics, tool_tip_position_and_jacobian

TRUE = {"Fc1": 2.3, "B1": 3.4, "Fc2": 0.27, "B2": 0.45, "k_wall": 1.2e5, "k_b_wall": 260.0}


def synthetic_log(scenario, true=TRUE):
    """A cubic joint trajectory through the thesis wall, τ by eq. 3.1.1's closed form
    (systems/analytic_arm.py, not the plant the estimator uses), F by the wall's law."""
    arm = scenario.arm
    t = np.arange(0.0, 1.0, 0.002)
    qc = np.array(inverse_kinematics(0.5, 0.3, arm.l1, arm.l2, -1))
    _, J = tool_tip_position_and_jacobian(*qc, arm.l1, arm.l2)
    inward = np.linalg.solve(np.array(J), [1.0, 0.0])  # joint direction moving the tip +x
    p = 4e-4 - 6e-3 * (t - 0.5) ** 2  # depth along the inward direction, > 0 in mid-run
    wiggle = (t - 0.2) * (t - 0.55) * (t - 0.9)
    q = qc + np.outer(p, inward) + np.outer(wiggle, [0.8, -1.5])
    v = np.outer(-12e-3 * (t - 0.5), inward) + np.outer(
        3 * t**2 - 2 * 1.65 * t + (0.11 + 0.18 + 0.495), [0.8, -1.5]
    )
    a = np.outer(np.full_like(t, -12e-3), inward) + np.outer(6 * t - 3.3, [0.8, -1.5])
    (x, _), Jq = tool_tip_position_and_jacobian(q[:, 0], q[:, 1], arm.l1, arm.l2)
    depth = x - 0.5  # the thesis wall x = 0.5, outward normal −x
    depth_rate = Jq[0][0] * v[:, 0] + Jq[0][1] * v[:, 1]
    F_N = np.where(
        depth > 0, true["k_wall"] * depth + true["k_b_wall"] * np.maximum(depth_rate, 0), 0.0
    )
    F = np.column_stack([-F_N, np.zeros_like(F_N)])
    tau = np.empty_like(q)
    vs = scenario.friction.velocity_scale
    for k in range(t.size):
        M = np.array(mass_matrix(arm, q[k, 1]))
        C = np.array(coriolis_times_velocity(arm, q[k, 1], *v[k]))
        JtF = np.array([Jq[0][j][k] * F[k, 0] + Jq[1][j][k] * F[k, 1] for j in (0, 1)])
        friction = [true[f"Fc{j + 1}"] * math.tanh(v[k, j] / vs) for j in (0, 1)]
        damping = [true[f"B{j + 1}"] * v[k, j] for j in (0, 1)]
        tau[k] = M @ a[k] + C + np.array(friction) + np.array(damping) - JtF
    return idf.MeasuredLog(t, q, tau, F=F, held=False)


def test_noise_free_log_recovers_every_parameter_to_1e_6():
    scenario = load_scenario("thesis_ch3")
    log = synthetic_log(scenario)
    regressions = idf.fit_log(log, scenario, list(idf.PARAMETERS))
    found = {n: e for r in regressions for n, e in zip(r.names, r.estimate, strict=True)}
    assert set(found) == set(TRUE)
    for name, value in TRUE.items():
        assert found[name] == pytest.approx(value, rel=1e-6), name


def _csv(tmp_path, text):
    path = tmp_path / "log.csv"
    path.write_text(text)
    return path


HEAD = "t [s],q1 [rad],q2 [rad],tau.base [N·m],tau.elbow [N·m],F_measured.x [N],F_measured.y [N]\n"


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ("0,0,0,0,0,0,0\n0.002,nan,0,0,0,0,0\n", "column 'q1 [rad]', row 2"),
        ("0,0,0,0,0,0,0\n0,0,0,0,0,0,0\n", "row 2: time 0.0 s does not increase"),
        ("0,0,0,0,0,0,0\n0.002,0,0,0,0,0,0\n", "the fit needs at least"),
    ],
)
def test_bad_logs_get_one_line_naming_the_row(tmp_path, body, expected):
    scenario = load_scenario("thesis_ch3")
    with pytest.raises(idf.LogError, match=re.escape(expected)):
        log = idf.read_measured_log(_csv(tmp_path, HEAD + body))
        idf.fit_log(log, scenario, ["B1"])


def test_column_map_names_a_missing_column_and_an_unknown_unit(tmp_path):
    path = _csv(tmp_path, "time,a\n0,1\n")
    maps = [idf.ColumnMap("t", "time", "s"), idf.ColumnMap("q1", "enc", "rad")]
    with pytest.raises(idf.LogError, match="no column 'enc' \\(signal q1\\)"):
        idf.read_measured_log(path, maps)
    with pytest.raises(idf.LogError, match="unit 'h' is not known for t"):
        idf.read_measured_log(path, [idf.ColumnMap("t", "time", "h")])


def test_filter_matrix_is_the_filter():
    smooth = idf.Filter(0.002)
    x = np.random.default_rng(0).normal(size=500)
    assert np.allclose(smooth.matrix(x.size) @ x, smooth(x), atol=1e-12)


def test_wall_covariance_matches_the_spread_over_noise_draws():
    """A short excitation (7 s press), noise-free, then 100 draws of the self-test's noise
    (0.5 N on the sensor; 2¹⁸-count encoders, their zero random): the spread of k and k_b
    over the draws is within a factor 1.3 of the mean stated σ (the draws' own error on
    the spread: ±7 %). The plain least-squares σ, blind to the filter's correlation, is
    1.8-2.2 times too small."""
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.studies.identify import SENSOR_NOISE, quantised

    overrides = ["duration=11.0", "controller.free_time=2.0"]
    scenario = load_scenario("identification/excitation.yaml", overrides)
    logs = simulate(scenario).logs
    rng = np.random.default_rng(3)
    step = 2 * math.pi / 2**18
    estimates, sds, naive = [], [], []
    for _ in range(100):
        F = logs["F_measured"] + rng.normal(0.0, SENSOR_NOISE, logs["F_measured"].shape)
        zero = rng.uniform(0.0, step, 2)
        log = idf.MeasuredLog(logs["t"], quantised(logs["q"] + zero) - zero, logs["tau"], F=F)
        (wall,) = idf.fit_log(log, scenario, ["k_wall", "k_b_wall"])
        estimates.append(wall.estimate)
        sds.append(np.sqrt(np.diag(wall.covariance)))
        e = wall.y - wall.Phi @ wall.estimate
        naive.append(np.sqrt(np.diag(np.linalg.inv(wall.Phi.T @ wall.Phi)) * np.var(e)))
    spread = np.std(estimates, axis=0)
    ratio = spread / np.mean(sds, axis=0)
    assert np.all((ratio > 1 / 1.3) & (ratio < 1.3)), ratio
    assert np.all(spread / np.mean(naive, axis=0) > 1.5)


def test_identified_yaml_of_a_run_folder_runs(tmp_path):
    """`contour run` of the excitation, `contour identify` of its log.npz without
    --scenario (the run folder's scenario.yaml), then `contour run identified.yaml`."""
    import json

    from contour_tracking.diagrams.cli import main

    run, fitted, rerun = tmp_path / "run", tmp_path / "id", tmp_path / "rerun"
    short = ["--set", "duration=9.0", "--set", "controller.free_time=2.0", "--no-figures"]
    assert main(["run", "identification/excitation.yaml", *short, "--out", str(run)]) == 0
    fit = ["--fit", "Fc1,B1,k_wall,k_b_wall", "--out", str(fitted)]
    assert main(["identify", str(run / "log.npz"), *fit]) == 0
    identified = load_scenario(str(fitted / "identified.yaml"))
    assert identified.wall.k_wall == pytest.approx(
        load_scenario(str(run / "scenario.yaml")).wall.k_wall, rel=1e-3
    )
    assert main(["run", str(fitted / "identified.yaml"), "--no-figures", "--out", str(rerun)]) == 0
    assert json.loads((rerun / "metrics.json").read_text())["status"] == "ok"


def test_a_log_outside_a_run_folder_needs_its_scenario(tmp_path):
    from contour_tracking.diagrams.studies.identify import identify

    path = _csv(tmp_path, HEAD + "0,0,0,0,0,0,0\n")
    with pytest.raises(idf.LogError, match="give --scenario"):
        identify(path, None, "B1", tmp_path / "out")


# A short free-motion excitation: 0.3 s to the free pose, 1.2 s of multi-sine (the
# joints reverse several times, where tanh(q̇/v_s) matters), no contact.
SHORT = ["duration=1.6", "controller.move_time=0.3", "controller.free_time=1.2"]
V_S = 1.3e-3  # the truth, against the scenario's 1e-3


def _short_log(overrides=(), encoder=False):
    from contour_tracking.diagrams.build import simulate
    from contour_tracking.diagrams.studies.identify import quantised

    truth = load_scenario(
        "identification/excitation.yaml", [*SHORT, f"friction.velocity_scale={V_S}", *overrides]
    )
    L = simulate(truth).logs
    q = quantised(L["q"]) if encoder else L["q"]
    return idf.MeasuredLog(L["t"], q, L["tau"], F=L["F_measured"])


def test_output_error_recovers_v_s_from_a_noise_free_log():
    """The log's τ replayed open-loop, restarted every second, each segment's initial
    q and q̇ fitted alongside: v_s back to 1e-6 (measured 1e-10; from the filter's
    states alone it was 0.6 % off)."""
    guess = load_scenario("identification/excitation.yaml", SHORT)
    fitted = idf.fit_output_error(_short_log(), guess, idf.parse_fit("v_s=2e-4:5e-3"), "open")
    assert fitted.names == ["v_s"]
    assert fitted.estimate[0] == pytest.approx(V_S, rel=1e-6)


def test_output_error_interval_against_the_spread_over_encoder_draws():
    """Four encoder zero offsets of 2¹⁸-count encoders on the same run: each 95 %
    interval covers the truth, and the spread of the estimates is within a factor 3
    of the mean stated σ (four draws pin a spread only to about ±40 %)."""
    from contour_tracking.diagrams.studies.identify import quantised

    guess = load_scenario("identification/excitation.yaml", SHORT)
    base = _short_log()
    rng = np.random.default_rng(5)
    step = 2 * math.pi / 2**18
    estimates, sds = [], []
    for _ in range(4):
        zero = rng.uniform(0.0, step, 2)
        log = idf.MeasuredLog(base.t, quantised(base.q + zero) - zero, base.tau, F=base.F)
        fitted = idf.fit_output_error(log, guess, idf.parse_fit("v_s=2e-4:5e-3"), "open")
        estimates.append(fitted.estimate[0])
        sds.append(math.sqrt(fitted.covariance[0, 0]))
        assert abs(estimates[-1] - V_S) <= idf.Z95 * sds[-1], (estimates[-1], sds[-1])
    ratio = np.std(estimates, ddof=1) / np.mean(sds)
    assert 1 / 3 < ratio < 3, ratio


def test_output_error_interval_carries_the_equation_error_estimates_it_holds():
    """B1 by equation error (0.03 % off noise-free, the filter's bias), then v_s by
    output error with B1 held there: v_s moves 15 times B1's relative error (0.4 %), so
    its interval covers the truth only with B1's covariance carried into it (alone σ
    was 0.15 %)."""
    log, guess = _short_log(), load_scenario("identification/excitation.yaml", SHORT)
    fit = idf.parse_fit("B1,v_s=2e-4:5e-3")
    held = idf.fit_log(log, guess, fit)
    identified = idf.with_values(guess, {"B1": held[0].estimate[0]})
    fitted = idf.fit_output_error(log, identified, fit, "open", held=held)
    assert fitted.carried == ["B1"]
    assert abs(fitted.estimate[0] - V_S) <= idf.Z95 * math.sqrt(fitted.covariance[0, 0])


def test_output_error_closed_loop_recovers_v_s_from_the_scenarios_own_log():
    """The loop closed with the scenario's controller from its start, on the noise-free
    log that scenario made with the true v_s: v_s back to 1e-6 (measured 1e-11)."""
    guess = load_scenario("identification/excitation.yaml", SHORT)
    fitted = idf.fit_output_error(_short_log(), guess, idf.parse_fit("v_s=2e-4:5e-3"), "closed")
    assert fitted.form == "closed"
    assert fitted.estimate[0] == pytest.approx(V_S, rel=1e-6)


def test_output_error_recovers_the_sensor_lag_in_contact():
    """A 1 s log (0.3 s moves, 0.1 s of multi-sine), on the wall from 0.65 s, the
    sensor's lag 3 ms against the guess's 2 ms: the replay from one start, q and q̇
    fitted alongside, brings τ_s back to 1e-6 (measured 1e-10) from F_N."""
    from contour_tracking.diagrams.build import simulate

    short = ["duration=1.0", "controller.move_time=0.3", "controller.free_time=0.1"]
    truth = load_scenario("identification/excitation.yaml", [*short, "sensor.time_constant=3e-3"])
    L = simulate(truth).logs
    assert np.count_nonzero(L["F_N"] > 0) > 100  # in contact for the lag to show
    log = idf.MeasuredLog(L["t"], L["q"], L["tau"], F=L["F_measured"])
    guess = load_scenario("identification/excitation.yaml", [*short, "sensor.time_constant=2e-3"])
    fitted = idf.fit_output_error(log, guess, idf.parse_fit("tau_s=5e-4:1e-2"), "open")
    assert fitted.estimate[0] == pytest.approx(3e-3, rel=1e-6)


def test_output_error_bounds_come_from_the_validation_range():
    hunt = load_scenario("thesis_ch3", ["wall.law=!HuntCrossley {}"])
    assert idf.output_error_bounds(hunt, "n_hc", None) == (1.0, 3.0)  # docs/model.md §18.4
    assert idf.validation_range(hunt, "alpha_hc")[:2] == (0.0, math.inf)
