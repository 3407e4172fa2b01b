# The default contour-tracking benchmark (issue 14): every controller of
# diagrams/controllers.yaml on three contours, the disc also with the task frame
# estimated, each under three frictions × two force references × two sensors.
# 4 cases × 12 combinations × 7 controllers = 336 runs of 10 s.
#
#     contour benchmark benchmarks/suites/default.yaml    # → out/benchmark/default/
#
# Results: docs/benchmark/leaderboard.md.
cases:
  line: {scenario: thesis_ch3}          # the thesis wall x = 0.5 m
  disc: {scenario: circle_convex}       # R = 0.1 m, convex
  fillet: {scenario: corner_fillet}     # a convex corner, 2 cm fillet
  disc_estimated:                       # the disc, n̂ from the measured force
    scenario: circle_convex
    overrides: ["controller.frame=!EstimatedFrame {}"]
variations:
  friction:
    frictionless: ["friction=!NoFriction {}"]
    joints: []                          # the calibrated Coulomb friction (Fc1 2, Fc2 0.2 N·m)
    joints_contact: ["wall.friction_coefficient=0.2"]
  force:
    constant: []                        # 10 N
    sine: ["references.force_profile=!ForceSine {amplitude: 2.0, frequency: 0.5, start: 3.0}"]
  sensor:
    ideal: []
    noisy: ["sensor.noise_std=0.5", "sensor.seed=1"]
controllers:
  - hybrid_fuzzy
  - hybrid_constant
  - hybrid_none
  - hybrid
  - impedance
  - admittance
  - parallel
