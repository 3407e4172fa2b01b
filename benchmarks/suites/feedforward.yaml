# The benchmark's feedforward axis (issue 28, docs/model.md §16): the thesis's hybrid
# controller (Table 3.2.2's gains) with each feedforward choice of the registry, on the
# three contours of the default suite, under its two frictions and two sensors; the
# noisy sensor's cases run 5 noise seeds. 3 contours × 2 frictions × (1 + 5 seeds) = 36
# combinations × 8 feedforwards = 288 runs of 10 s. The fuzzy tuner enters at its thesis
# parameters and re-tuned; every peer that declares gains at those `contour tune` found
# for it (the *_tuned entries of diagrams/controllers.yaml: the same procedure and
# budget as the controllers); the friction model at the scenario's true friction (its
# parameters are the model's: the upper bound no real arm reaches). Not entered: the
# iterative learning, which learns between passes and in one 10 s pass is its constant
# gains (docs/tuner_peers.md runs it over repeated passes). A separate suite, not an
# axis of default.yaml, which would pass its 10 minutes on 2 cores.
#
#     contour benchmark benchmarks/suites/feedforward.yaml    # → out/benchmark/feedforward/
#
# Results: docs/benchmark_feedforward/leaderboard.md.
cases:
  line: {scenario: thesis_ch3}          # the thesis wall x = 0.5 m
  disc: {scenario: circle_convex}       # R = 0.1 m, convex
  fillet: {scenario: corner_fillet}     # a convex corner, 2 cm fillet
variations:
  friction:
    joints: []                          # the calibrated Coulomb friction (Fc1 2, Fc2 0.2 N·m)
    joints_contact: ["wall.friction_coefficient=0.2"]
  sensor:
    ideal: []
    noisy: ["sensor.noise_std=0.5"]
seeds: 5                                # per noisy case, sensor.seed = 1 … 5
ranking:                                # the default suite's rule
  force_rms: 2
  e_s_rms: 1
  impact_peak: 1
  lift_offs: 1
  chattering: 1
  effort: 0.5
titles:
  line: thesis line (x = 0.5 m)
  disc: convex disc (R = 0.1 m)
  fillet: convex corner (2 cm fillet)
  joints: joint friction
  joints_contact: joint + contact friction (μ 0.2)
  ideal: ideal sensor
  noisy: noisy sensor (σ 0.5 N)
controllers:
  - hybrid_fuzzy
  - hybrid_fuzzy_tuned
  - hybrid_constant
  - hybrid_none
  - hybrid_gradient_tuned
  - hybrid_friction_model
  - hybrid_adaptive_friction_tuned
  - hybrid_disturbance_observer_tuned
