# The full contour-tracking benchmark, for a Dask cluster (issue 29): every shipped
# contour, each also with the task frame estimated from the force, the 3-link arm on
# the line and the disc, under three frictions × two force references × two wall
# stiffnesses × two sensors, the noisy sensor's cases over 10 noise seeds.
# 16 cases × (12 + 12 × 10) combinations × 7 controllers = 14 784 runs of 10 s: about
# 4 core-hours, 6 minutes on a 40-core cluster. Every axis is a suite variation: the
# arm, the loop and the approach are cases or variations (their overrides) here.
#
#     dask scheduler --port 8786                      # one machine
#     dask worker tcp://SCHEDULER:8786 --nthreads 1   # on each worker machine, per core
#     contour benchmark benchmarks/suites/full.yaml --scheduler tcp://SCHEDULER:8786 \
#         --out out/benchmark/full
#
# The workers need this package installed (pip install -e ".[dask]") and write the runs'
# folders under --out, so OUT is a shared filesystem (or the workers run where the
# command does). A rerun resumes from OUT/results.csv.
cases:
  line: {scenario: thesis_ch3}
  line_estimated: {scenario: thesis_ch3, overrides: ["controller.frame=!EstimatedFrame {}"]}
  inclined: {scenario: inclined_line}
  inclined_estimated: {scenario: inclined_line_estimated}
  disc: {scenario: circle_convex}
  disc_estimated: {scenario: circle_convex_estimated}
  concave: {scenario: circle_concave}
  concave_estimated: {scenario: circle_concave_estimated}
  fillet: {scenario: corner_fillet}
  fillet_estimated: {scenario: corner_fillet_estimated}
  sine_wall: {scenario: sine_wall}
  sine_wall_estimated: {scenario: sine_wall_estimated}
  arm3_line: {scenario: planar3_line}
  arm3_disc: {scenario: planar3_disc}
  arm3_line_vertical: {scenario: planar3_line_vertical}
  arm3_disc_vertical: {scenario: planar3_disc_vertical}
variations:
  friction:
    frictionless: ["friction=!NoFriction {}"]
    joints: []
    joints_contact: ["wall.friction_coefficient=0.2"]
  force:
    constant: []
    sine: ["references.force_profile=!ForceSine {amplitude: 2.0, frequency: 0.5, start: 3.0}"]
  wall:
    soft: []                            # k_wall 1e5 N/m, the thesis's
    stiff: ["wall.k_wall=3e5"]
  sensor:
    ideal: []
    noisy: ["sensor.noise_std=0.5"]
seeds: 10
ranking: {force_rms: 2, e_s_rms: 1, impact_peak: 1, lift_offs: 1, chattering: 1, effort: 0.5}
titles:
  line: thesis line
  inclined: inclined line
  disc: convex disc
  concave: concave disc
  fillet: convex corner (2 cm fillet)
  sine_wall: sine wall
  arm3_line: 3-link arm, line
  arm3_disc: 3-link arm, disc
  frictionless: no friction
  joints: joint friction
  joints_contact: joint + contact friction (μ 0.2)
  constant: constant 10 N
  sine: 10 N + 2 N sine
  soft: wall 1e5 N/m
  stiff: wall 3e5 N/m
  ideal: ideal sensor
  noisy: noisy sensor (σ 0.5 N)
tuning: {train: tune_train.yaml, test: tune_test.yaml}
controllers:
  - hybrid_fuzzy
  - hybrid_constant
  - hybrid_none
  - hybrid
  - impedance
  - admittance
  - parallel
  # After `contour tune` wrote them and they were promoted to diagrams/controllers.yaml,
  # the feedforward peers on the hybrid controller join here too: hybrid_fuzzy_tuned,
  # hybrid_gradient_tuned, hybrid_adaptive_friction_tuned.
