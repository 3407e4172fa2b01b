# Thesis chapter 4: as chapter 3, but the feedforward gains are tuned online by the fuzzy
# rule base (eq. 4.1-4.3, Tables 4.1-4.3), starting from k_V = k_F = 1 (figure 4.8).
# Friction, start pose, derivative cut-off, duration and simulator are those of
# thesis_ch3.yaml, fixed there by the chapter 3 calibration (tests/test_calibration.py
# holds them to its choice): nothing here is tuned to chapter 4.
feedforward: !FuzzyTunerParameters {}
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
