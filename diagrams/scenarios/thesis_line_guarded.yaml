# thesis_ch3 (constant k_V = k_F = 1.5, the calibrated friction and derivative filter)
# reaching the wall through a guarded approach (docs/model.md §18): the tool starts at rest
# 5 mm off the wall x = 0.5 m, moves along the wall's normal at 5 mm/s under velocity
# control, and hands over to the hybrid controller's force law over 0.2 s once the
# sensed normal force passes 1 N. 5 mm rather than thesis_ch3's 3 cm: at 5 mm/s the
# approach takes about 1 s instead of 6.
feedforward: !ConstantGains
  k_V: 1.5
  k_F: 1.5
friction:
  Fc1: 2.0
  Fc2: 0.2
controller:
  derivative: !LowPassDerivative
    cutoff: 3.0
approach: !GuardedApproach
  speed: 0.005
  contact_force: 1.0
start:
  tip: [0.495, 0.35]
  elbow_sign: -1
duration: 10.0
