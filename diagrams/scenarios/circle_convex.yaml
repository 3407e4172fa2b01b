# A convex contour (docs/model.md §6.3): chapter 3's experiment (constant k_V = k_F = 1.5, the
# calibrated friction, start pose and derivative filter of thesis_ch3.yaml) on a solid
# disc of radius 0.1 m centred at (0.6, 0.3) m instead of the straight wall. The
# controller's frame is the disc's normal and tangent at the measured tip each sample
# (the known frame). s = 0 where the disc faces the base, at (0.5, 0.3) with the thesis
# wall's normal (−1, 0); the 5 cm move follows the disc clockwise, 29° of arc, well
# inside the arm's 0.68 m reach. The tool starts 3 cm off along that normal, with the
# elbow at q2 < 0 as in thesis_ch3 (first contact away from the arm's lightest direction).
wall:
  contour: !Circle
    centre: [0.6, 0.3]
    radius: 0.1
    solid: disc
    start_angle: 3.141592653589793
start:
  tip: [0.47, 0.3]
  elbow_sign: -1
duration: 10.0
