"""`contour study-peers` (diagrams/studies/tuner_peers.py): which peers it enters and
at which gains, what each setting's run is, and the shares on hand-made results."""

from contour_tracking.diagrams.scenario import load_scenario
from contour_tracking.diagrams.studies.tuner_peers import peers, setting_specs, shares
from contour_tracking.systems.choices import FEEDFORWARD

TUNED = {
    "hybrid_fuzzy_tuned": [
        "controller=!HybridControllerParameters {}",
        "feedforward=!FuzzyTunerParameters {}",
        "feedforward.learning_rate=0.002",
    ],
    "hybrid_gradient_tuned": [
        "controller=!HybridControllerParameters {}",
        "feedforward=!GradientTunerParameters {}",
        "feedforward.learning_rate=2.5",
    ],
}


def test_a_tuned_peer_replaces_its_defaults_and_the_fuzzy_tuner_runs_both():
    labels = [label for label, _ in peers(TUNED)]
    assert labels[:2] == ["fuzzy", "fuzzy (tuned)"]
    assert "gradient (tuned)" in labels and "gradient" not in labels
    assert {"friction_model ×0.5", "friction_model ×1.5"} <= set(labels)
    for choice in FEEDFORWARD:  # every registered choice enters, tuned or not
        assert any(label.split(" ")[0] == choice.name for label in labels), choice.name
    assert len(labels) == len(set(labels))


def test_a_tuned_entry_keeps_the_settings_cutoff_and_friction():
    setting = {"Fc1": 1.5, "Fc2": 0.1, "tip": [0.47, 0.2], "elbow_sign": 1, "cutoff": 6.0}
    labelled = peers(TUNED)
    specs = dict(
        zip([label for label, _ in labelled], setting_specs(setting, labelled), strict=True)
    )
    scenario = load_scenario(*specs["gradient (tuned)"])
    assert scenario.controller.derivative.cutoff == 6.0
    assert scenario.friction.Fc1 == 1.5 and scenario.start.tip == [0.47, 0.2]
    assert scenario.feedforward.learning_rate == 2.5
    thesis = load_scenario(*specs["fuzzy"])
    assert thesis.controller.derivative.cutoff == 6.0
    assert type(thesis.feedforward).__name__ == "FuzzyTunerParameters"


def test_shares_count_strict_wins_and_a_missing_window_against_the_fuzzy_tuner():
    # 3 settings × (fuzzy, peer) × 1 window rule × (force, tangential, Γ).
    results = [
        [[[1.0, 2.0, 3.0]], [[2.0, 2.0, 1.0]]],  # fuzzy wins force; tie; loses Γ
        [[[1.0, 1.0, None]], [[0.5, 3.0, 1.0]]],  # loses; wins; no window: counts against
        [[[1.0, 1.0, 1.0]], [[None, 2.0, 2.0]]],  # the peer has no window: against too
    ]
    found = shares(results, ["fuzzy", "peer"])
    assert list(found) == ["peer"]
    assert found["peer"] == [[1 / 3, 2 / 3, 1 / 3]]
