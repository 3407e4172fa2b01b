# A convex corner (docs/model.md §6.5): chapter 3's experiment (constant k_V = k_F = 1.5, the
# calibrated friction and derivative filter) on a polyline up x = 0.5 m to y = 0.35 m,
# then right along y = 0.35 m, the corner rounded with a 2 cm fillet and the solid on the
# right of travel (x > 0.5, then y < 0.35). The 8 cm reference runs from y = 0.3 m round
# the fillet (3.1 cm of arc) onto the top face, inside the arm's reach; the tool, lagging
# it by about 2.5 cm as on the thesis wall, ends about 70° round the fillet. It starts
# 3 cm off the first face, elbow at q2 < 0; the known frame.
wall:
  contour: !FilletedPolyline
    points: [[0.5, 0.2], [0.5, 0.35], [0.65, 0.35]]
    fillet_radius: 0.02
references:
  distance: 0.08
start:
  tip: [0.47, 0.3]
  elbow_sign: -1
duration: 10.0
