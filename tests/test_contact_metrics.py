"""Contact events, the run's status and the statistics window, on synthetic F_N whose
bounces and lift-offs are placed by hand, and on a real run that never touches."""

import re
from pathlib import Path

import numpy as np
import pytest

from contour_tracking.diagrams.build import simulate
from contour_tracking.diagrams.metrics import (
    SETTLE_AFTER_BOUNCING,
    compute_metrics,
    contact_events,
    torque_effort,
    torque_saturation,
)
from contour_tracking.diagrams.scenario import load_scenario

DT = 0.002  # s


def _logs(F_N, tau_cmd=None):
    F_N = np.asarray(F_N, dtype=float)
    t = DT * np.arange(F_N.size)
    tau_cmd = np.zeros((t.size, 2)) if tau_cmd is None else tau_cmd
    return {
        "t": t,
        "F_N": F_N,
        "F_ref": np.full_like(t, 10.0),
        "e_s": np.zeros_like(t),
        "v_n": np.zeros_like(t),
        "tau_cmd": tau_cmd,
        "tau": np.clip(tau_cmd, [-200.0, -40.0], [200.0, 40.0]),
    }


def _bouncing():
    """Off until sample 100 (0.2 s); contacts of 10, 8 and 6 samples with 20-, 15- and
    5-sample gaps; a landing at sample 164 (0.328 s) that holds to the end (2 s)."""
    F = np.zeros(1001)
    F[100:110] = 60.0  # peak 60 N at the first impact
    F[130:138] = 30.0
    F[153:159] = 20.0
    F[164:] = 10.0
    return F


def test_bounces_counted_and_dated_by_hand():
    events = contact_events(_logs(_bouncing()))
    assert events["first_contact_time"] == pytest.approx(0.2)
    assert events["lift_offs"] == 3
    assert events["time_off_wall"] == pytest.approx((20 + 15 + 5) * DT)
    assert events["bouncing_end_time"] == pytest.approx(164 * DT)
    assert events["impact_peak_force"] == 60.0
    assert events["lift_offs_after_bouncing"] == 0


def test_statistics_start_after_the_bouncing():
    F = _bouncing()
    F[164 : 164 + round(SETTLE_AFTER_BOUNCING / DT)] = 25.0  # ringing inside the settle time
    metrics = compute_metrics(_logs(F))
    assert metrics["status"] == "ok"
    assert metrics["window"][0] == pytest.approx(164 * DT + SETTLE_AFTER_BOUNCING)
    # the window holds the settled 10 N only: the ringing and the impacts are outside it
    assert metrics["normal_force"] == {"min": 10.0, "max": 10.0, "rms": 10.0}
    assert metrics["normal_force_error"]["rms"] == 0.0


def test_a_lift_off_after_the_bouncing_is_lost_contact():
    F = _bouncing()
    F[700:720] = 0.0  # 1.4 s: the tool leaves the wall for 40 ms, long after the bouncing
    metrics = compute_metrics(_logs(F))
    assert metrics["status"] == "lost_contact"
    assert metrics["lift_offs"] == 4 and metrics["lift_offs_after_bouncing"] == 1
    assert metrics["time_off_wall"] == pytest.approx((40 + 20) * DT)


def test_ending_off_the_wall_counts_its_lift_off():
    F = _bouncing()
    F[900:] = 0.0
    metrics = compute_metrics(_logs(F))
    assert metrics["status"] == "lost_contact"
    assert metrics["lift_offs_after_bouncing"] == 1
    assert metrics["time_off_wall"] == pytest.approx((40 + 101) * DT)


def test_bouncing_that_never_ends_has_no_window():
    F = np.zeros(1001)
    for start in range(100, 1000, 30):  # 20 ms contacts every 60 ms, to the end
        F[start : start + 10] = 15.0
    metrics = compute_metrics(_logs(F))
    assert metrics["status"] == "lost_contact"
    assert metrics["bouncing_end_time"] is None
    assert metrics["window"][0] is None and metrics["normal_force"]["rms"] is None
    assert metrics["statistics_note"] == "the first-contact bouncing never ends"
    assert metrics["impact_peak_force"] == 15.0


def test_diverged_overrides_the_contact_status():
    assert compute_metrics(_logs(_bouncing()), diverged=True)["status"] == "diverged"


def test_a_window_can_be_asked_for():
    metrics = compute_metrics(_logs(_bouncing()), window_start=0.25)
    assert metrics["window"][0] == 0.25
    assert metrics["normal_force"]["max"] == 30.0  # from sample 125: the second bounce on


def test_saturation_is_the_fraction_of_clamped_samples():
    tau_cmd = np.zeros((1001, 2))
    tau_cmd[:100, 0] = 250.0  # 100 of 1001 samples above the base motor's 200 N·m
    tau_cmd[:10, 1] = -41.0  # 10 below the elbow's −40 N·m
    tau_cmd[10:20, 1] = 40.0  # at the limit: not clamped
    saturation = torque_saturation(_logs(_bouncing(), tau_cmd))
    assert saturation == pytest.approx([100 / 1001, 10 / 1001])


def test_saturation_counts_commands_beyond_the_capacities_not_a_delayed_torque():
    # A one-sample computation delay (docs/model.md §21): tau is tau_cmd a sample late,
    # so the two differ at every change of the command, though nothing is clamped.
    tau_cmd = np.zeros((1001, 2))
    tau_cmd[:, 0] = 150.0 * np.sin(np.arange(1001) * 0.05)  # within 200 N·m
    tau_cmd[:50, 1] = 45.0  # 50 samples beyond the elbow's 40 N·m
    logs = _logs(_bouncing(), tau_cmd)
    logs["tau"] = np.clip(np.vstack([[0.0, 0.0], tau_cmd[:-1]]), [-200, -40], [200, 40])
    assert torque_saturation(logs) == pytest.approx([0.0, 50 / 1001])
    # Another arm's capacities, as SimulationResult.torque_limits gives them.
    assert torque_saturation(logs, (100.0, 50.0)) == pytest.approx(
        [np.mean(np.abs(tau_cmd[:, 0]) > 100.0), 0.0]
    )


def test_a_run_that_never_touches_says_so():
    # Sampling every 10 ms, the thesis arm never reaches the wall in 2 s (the issue's
    # example of a run reported `ok` before).
    scenario = load_scenario("thesis_ch3", ["controller.period=0.01", "duration=2"])
    metrics = compute_metrics(simulate(scenario).logs)
    assert metrics["status"] == "never_touched"
    assert metrics["first_contact_time"] is None and metrics["lift_offs"] == 0
    assert metrics["tangential_position_error"] == {"min": None, "max": None, "rms": None}
    assert metrics["statistics_note"] == "never touched the wall"


def test_torque_chattering_and_effort_over_the_window_by_hand():
    t = np.arange(6) * 0.002
    tau = np.array([[9.0, 9.0], [1.0, 0.0], [2.0, -1.0], [2.0, 1.0], [0.0, 1.0], [0.0, 0.0]])
    window = t >= 0.002  # the first sample (an impact, say) is left out
    effort = torque_effort({"t": t, "tau": tau}, window)
    # |Δτ| from sample 1 on: (1 + 1) + (0 + 2) + (2 + 0) + (0 + 1) = 7 N·m
    assert effort["torque_chattering"] == pytest.approx(7.0)
    # Σ τ²·T from sample 1 on: (1 + 5 + 5 + 1 + 0)·0.002
    assert effort["torque_effort"] == pytest.approx(12.0 * 0.002)
    assert torque_effort({"t": t, "tau": tau}, np.zeros(6, bool))["torque_effort"] is None


def test_statistics_that_exist_need_no_note():
    assert compute_metrics(_logs(_bouncing()))["statistics_note"] is None


@pytest.mark.parametrize(
    "diverged, note",
    [
        (False, "no samples in the statistics window (from 0.528 s)"),
        (True, "the run diverged before the statistics window (from 0.528 s)"),
    ],
)
def test_a_log_that_ends_before_the_window_says_so(diverged, note):
    # Settled at 0.328 s, the log ends at 0.5 s: before the window opens at 0.528 s.
    F = _bouncing()[:251]
    metrics = compute_metrics(_logs(F), diverged=diverged)
    assert metrics["normal_force"]["min"] is None
    assert metrics["statistics_note"] == note


def test_compute_metrics_returns_the_keys_the_model_document_lists():
    text = (Path(__file__).resolve().parents[1] / "docs" / "model.md").read_text()
    listed = text.split("`compute_metrics(logs)` returns, in this order:")[1].split("\n\n")[0]
    keys = re.findall(r"`(\w+)`", listed)
    logs = dict(_logs(_bouncing()), normal_angle_error=np.zeros(1001))  # an estimated frame
    assert list(compute_metrics(logs)) == keys
