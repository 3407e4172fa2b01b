# Does the fuzzy tuner's advantage hold across wall stiffness and joint friction?
#
# The thesis compares the two feedforwards at one wall (k_wall = 1e5 N/m) and one
# friction: chapter 3's constant gains k_V = k_F = 1.5 against chapter 4's fuzzy online
# tuning (from k_V = k_F = 1). Here both run on walls from 1e4 to 1e6 N/m and with base-
# joint Coulomb friction Fc1 from none to 2 N·m (the calibrated value); everything else
# (elbow friction Fc2, start pose, derivative filter) is thesis_ch4.yaml's.
#
#     contour sweep sweeps/fuzzy_advantage.yaml     # → out/fuzzy_advantage/
#
# The finding: docs/sweep_fuzzy_advantage.md.
scenario: thesis_ch4
common: ["duration=10"]
variants:
  constant: ["feedforward=!ConstantGains {k_V: 1.5, k_F: 1.5}"]
  fuzzy: ["feedforward=!FuzzyTunerParameters {}"]
grid:
  wall.k_wall: [1e4, 3e4, 1e5, 3e5, 1e6]  # N/m
  friction.Fc1: [0, 0.5, 2]  # N·m
plot: {x: wall.k_wall, y: "force_error_rms [N]", log_x: true, log_y: true}
