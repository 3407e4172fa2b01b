# circle_convex (chapter 3's experiment on the solid disc of radius 0.1 m centred at
# (0.6, 0.3) m) reaching the disc through a guarded approach (docs/model.md §18): the
# tool starts at rest 5 mm off the disc along its normal (−1, 0) at s = 0, moves along
# that normal at 5 mm/s under velocity control, and hands over to the hybrid
# controller's force law over 0.2 s once the sensed normal force passes 1 N.
feedforward: !ConstantGains
  k_V: 1.5
  k_F: 1.5
friction:
  Fc1: 2.0
  Fc2: 0.2
controller:
  derivative: !LowPassDerivative
    cutoff: 3.0
wall:
  contour: !Circle
    centre: [0.6, 0.3]
    radius: 0.1
    solid: disc
    start_angle: 3.141592653589793
approach: !GuardedApproach
  speed: 0.005
  contact_force: 1.0
start:
  tip: [0.495, 0.3]
  elbow_sign: -1
duration: 10.0
