"""The guarded approach (systems/guarded_approach.py, docs/model.md §18): the bumpless
handover, the switch back on contact loss, and first contact without lift-offs."""

import numpy as np
import pytest

from contour_tracking.diagrams.build import build_diagram, simulate
from contour_tracking.diagrams.metrics import compute_metrics
from contour_tracking.diagrams.scenario import load_scenario

# N·m: the largest change of either joint's torque command from the sample before the
# switch to the switch sample. The approach law's own sample-to-sample change near the
# wall is ~0.2 N·m; the hybrid controller's push there differs from the approach law's
# by ~10 N along the normal, ~4 N·m at the base, which an unblended switch would apply
# at once.
BUMPLESS_TOLERANCE = 0.5


def _run(name, *overrides):
    scenario = load_scenario(name, ["duration=3.0", *overrides])
    return simulate(scenario).logs


def test_no_approach_adds_no_system():
    plain = build_diagram(load_scenario("thesis_ch3")).diagram
    guarded = build_diagram(load_scenario("thesis_line_guarded")).diagram
    assert not plain.GetSubsystemByName("controller").HasOutputPort("approach_state")
    assert guarded.GetSubsystemByName("controller").HasOutputPort("approach_state")
    assert "phase" not in simulate(load_scenario("thesis_ch3", ["duration=0.1"])).logs


def test_bumpless_switch():
    logs = _run("thesis_line_guarded")
    switches = np.flatnonzero(np.diff(logs["phase"]) != 0) + 1
    assert switches.size == 1 and logs["phase"][switches[0]] == 1.0
    k = switches[0]
    assert logs["F_measured"][k, 0] ** 2 + logs["F_measured"][k, 1] ** 2 > 1.0  # F_s > 1 N
    jump = np.abs(logs["tau_cmd"][k] - logs["tau_cmd"][k - 1]).max()
    assert jump <= BUMPLESS_TOLERANCE
    # And the controller takes over fully within ramp_time.
    assert logs["handover"][k] == 0.0
    assert logs["handover"][k + round(0.2 / 0.002)] == pytest.approx(1.0)


def test_switch_without_handover_jumps():
    """The tolerance above is tight: a handover of one sample (ramp_time = T) jumps."""
    logs = _run("thesis_line_guarded", "approach.ramp_time=0.002")
    k = np.flatnonzero(np.diff(logs["phase"]) != 0)[0] + 1
    assert np.abs(logs["tau_cmd"][k + 1] - logs["tau_cmd"][k]).max() > 2 * BUMPLESS_TOLERANCE


def test_switch_back_on_contact_loss():
    # ref_n drops to 0 at 2.5 s: the hybrid's push (k_F·ref_n + U_PID_F) falls to about
    # 0, the sensed force stays below contact_force, and after loss_time the approach
    # law takes over again and brings the tool back to 1 N.
    logs = _run(
        "thesis_line_guarded",
        "references.force_profile=!ForceStep {time: 2.5, value: 0.0}",
        "duration=4.0",
    )
    t, phase = logs["t"], logs["phase"]
    edges = np.flatnonzero(np.diff(phase) != 0) + 1
    assert phase[edges].tolist()[:2] == [1.0, 0.0]
    back = t[edges[1]]
    F = np.hypot(*logs["F_measured"].T)
    below = t[(t > 2.5) & (F <= 1.0)]
    # Back to the approach loss_time after the force last fell below contact_force.
    assert back == pytest.approx(below[0] + 0.05, abs=0.0045)
    assert logs["handover"][-1] == 0.0 or phase[-1] == 1.0


@pytest.mark.parametrize("name", ["thesis_line_guarded", "circle_convex_guarded"])
def test_first_contact_without_lift_offs_at_5_mm_per_s(name):
    metrics = compute_metrics(_run(name))
    assert metrics["status"] == "ok"
    assert metrics["lift_offs"] == 0
    assert metrics["impact_peak_force"] <= 20.0
    assert metrics["contact_normal_speed"] <= 0.0055


def test_damping_speed_reference_fades_with_the_handover():
    # On the disc at 1 cm/s a constant speed reference pushes b_a·v = 20 N more once the
    # wall has stopped the tool: the impact peak was 19.8 N with it, 17.4 N with (1 − w)·v.
    metrics = compute_metrics(_run("circle_convex_guarded", "approach.speed=0.01"))
    assert metrics["lift_offs"] == 0
    assert metrics["impact_peak_force"] <= 18.5
