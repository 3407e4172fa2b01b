# The default contour-tracking benchmark (issues 14, 29): every controller of
# diagrams/controllers.yaml on three contours, the disc also with the task frame
# estimated, each under two frictions and two sensors; the noisy sensor's cases run 5
# noise seeds. 4 contours × 2 frictions × (1 + 5 seeds) = 48 combinations × 7
# controllers = 336 runs of 10 s. Every case is judged on one window, the same for every
# controller: the transient from first contact, the steady metrics from steady_from
# (2 s) to the end. Sized to run in under 10 minutes on 2 cores at the default accuracy
# (measured: 389 s, docs/results/performance.md): a noisy sensor's run takes 1.1-4.7
# times an ideal one (median run times of this suite, impedance to the fuzzy hybrid: the
# force loops' chattering shortens the integrator's steps), and the earlier 1008-run form
# (also frictionless, and a sine force reference) ran at 40 runs/min, ~25 min;
# benchmarks/suites/full.yaml has every axis. The force axis keeps its one option so
# that the cases keep the names they have there.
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
    joints: []                          # the calibrated Coulomb friction (Fc1 2, Fc2 0.2 N·m)
    joints_contact: ["wall.friction_coefficient=0.2"]
  force:
    constant: []                        # 10 N
  sensor:
    ideal: []
    noisy: ["sensor.noise_std=0.5"]
seeds: 5                                # per noisy case, sensor.seed = 1 … 5
ranking:                                # a case's score: the weighted mean of these ranks
  force_rms: 2                          # the task: the normal force
  e_s_rms: 1
  impact_peak: 1
  lift_offs: 1
  chattering: 1
  effort: 0.5
titles:
  line: thesis line (x = 0.5 m)
  disc: convex disc (R = 0.1 m)
  fillet: convex corner (2 cm fillet)
  disc_estimated: convex disc, frame estimated from the force
  joints: joint friction
  joints_contact: joint + contact friction (μ 0.2)
  constant: constant 10 N
  ideal: ideal sensor
  noisy: noisy sensor (σ 0.5 N)
tuning:                                 # contour tune benchmarks/suites/default.yaml
  train: tune_train.yaml
  test: tune_test.yaml
controllers:
  - hybrid_fuzzy
  - hybrid_constant
  - hybrid_none
  - hybrid
  - impedance
  - admittance
  - parallel
