# A straight wall at 30° (docs/model.md §6.2): chapter 3's experiment (constant k_V = k_F = 1.5,
# the calibrated friction and derivative filter) on the line through (0.5, 0.35) m with
# outward normal (−cos 30°, sin 30°); the 5 cm move runs along its tangent
# (sin 30°, cos 30°), up and to the right. The tool starts 3 cm off along the normal,
# with the elbow at q2 < 0 as in thesis_ch3. s is the position along the tangent, not y.
wall:
  line: !PointNormalLine
    point: [0.5, 0.35]
    normal: [-0.8660254037844386, 0.5]
start:
  tip: [0.47401923788646686, 0.365]
  elbow_sign: -1
duration: 10.0
