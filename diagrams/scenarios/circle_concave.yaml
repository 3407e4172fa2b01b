# A concave contour (docs/model.md §6.3): chapter 3's experiment (constant k_V = k_F = 1.5, the
# calibrated friction and derivative filter) with the tool inside a hole of radius 0.1 m
# centred at (0.4, 0.3) m, pressing outward on the solid around it. The controller's
# frame is the hole's normal and tangent at the measured tip (the known frame). s = 0 at
# (0.5, 0.3), where the normal is the thesis wall's (−1, 0); the 5 cm move follows the
# hole anticlockwise, 29° of arc, inside the arm's reach. The tool starts 3 cm inside,
# with the elbow at q2 < 0 as in thesis_ch3.
wall:
  contour: !Circle
    centre: [0.4, 0.3]
    radius: 0.1
    solid: hole
    start_angle: 0.0
start:
  tip: [0.47, 0.3]
  elbow_sign: -1
duration: 10.0
