# Thesis chapter 3: hybrid force/velocity control with constant feedforward gains
# k_V = k_F = 1.5 (Table 3.2.1). Every other value is the default of its dataclass, which
# is the thesis's table: arm Table 3.1.1, wall Table 3.2.3, gains Table 3.2.2, references
# of section 3.2 (10 N; 1 cm/s trapezoid with 1 s ramps over 5 cm in +y).
#
# What the thesis does not give (docs/model.md §15), chosen here:
# - Coulomb friction (tanh-smoothed), start pose and the derivative filter's cut-off:
#   chosen together by the calibration study against the chapter 3 numbers only
#   (`contour calibrate`, docs/calibration.md): the admissible grid point whose force
#   and y-error ranges lie closest to the thesis's, admissible meaning that it and its
#   neighbouring cut-offs keep the tool on the wall and settle. The derivative study
#   (docs/derivative_study.md) shows the raw difference failing and the stable band.
#   The values below equal the defaults and are written out so the experiment reads
#   whole; tests/test_calibration.py holds both to the choice the study records in
#   docs/calibration.json (nothing reads docs/ at run time).
# - start: the tool tip at rest 3 cm off the wall x = 0.5 m ("positioned at a distance
#   from the wall"), at y = 0.35 m, elbow q2 < 0.
# - duration: 10 s, beyond the 8 s at which the thesis reads a steady state.
# - simulator: error-controlled RK3 at accuracy 3e-7 (diagrams/scenario.py, DEFAULT_ACCURACY;
#   docs/convergence.md: Drake's 1e-4 leaves the chattering measures unconverged); the plant is
#   continuous, the controller samples every 2 ms with a zero-order hold.
feedforward: !ConstantGains
  k_V: 1.5
  k_F: 1.5
friction:
  Fc1: 2.0
  Fc2: 0.2
controller:
  derivative: !LowPassDerivative
    cutoff: 3.0
start:
  tip: [0.47, 0.35]
  elbow_sign: -1
duration: 10.0
