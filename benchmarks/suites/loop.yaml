# The benchmark with a `loop` axis (issue 26, docs/model.md §21): every controller of
# diagrams/controllers.yaml on the thesis line and the convex disc, in the ideal loop
# and in a "typical direct-drive arm" loop. 2 cases × 2 loops × 7 controllers = 28 runs
# of 10 s. A separate suite, not an axis of default.yaml: that would double its 336
# runs, and the profile's 1 kHz actuator lag makes the integrator take steps of
# ~1/(2π·1 kHz). Measured on 2 shared cores: hybrid_fuzzy on the line took 4.2 s ideal
# and 377 s with this profile (it loses contact, 418 lift-offs: a one-sample delay is
# past its force loop's margin, docs/sweep_loop_limits.md), so the default suite with
# the axis could not stay under 10 minutes; this one may take an hour or more.
#
#     contour benchmark benchmarks/suites/loop.yaml    # → out/benchmark/loop/
#
# The direct-drive profile: representative values of the kind found in direct-drive
# motor, servo-amplifier and encoder datasheets, not measured on any one arm:
# - delay_samples 1: one sample of computation delay at the controller's 500 Hz
#   (T = 2 ms), the command of sample k applied at k + 1;
# - actuator_bandwidth 1000 Hz: the current (torque) loop of a direct-drive amplifier,
#   typically ~1 kHz or more;
# - encoder_counts 2^18 = 262144 counts/rev: in the 2^17-2^20 of direct-drive encoders;
# - velocity_cutoff 100 Hz: the backward difference of the counts low-passed at the
#   upper end of the usual 50-100 Hz velocity filters;
# - the force sensor read at every sample (its rate left at the controller's).
cases:
  line: {scenario: thesis_ch3}          # the thesis wall x = 0.5 m
  disc: {scenario: circle_convex}       # R = 0.1 m, convex
variations:
  loop:
    ideal: []
    direct_drive:
      - "loop.delay_samples=1"
      - "loop.actuator_bandwidth=1000"
      - "loop.encoder_counts=262144"
      - "loop.velocity_cutoff=100"
controllers:
  - hybrid_fuzzy
  - hybrid_constant
  - hybrid_none
  - hybrid
  - impedance
  - admittance
  - parallel
