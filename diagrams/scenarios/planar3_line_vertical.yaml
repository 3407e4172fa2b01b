# planar3_line in a vertical plane: gravity along −y, and every controller adds g(q)
# from the plant (docs/model.md §17.3).
# k_Pv = 200 N·s/m for the sampled velocity loop's bound, as planar3_line.yaml says.
arm: !UrdfArm
  path: planar_3link.urdf
  plane: vertical
  posture: [0.2, -1.2, -0.8]
  posture_stiffness: 5.0
  null_damping: 1.0
controller:
  k_Pv: 200.0
friction: !NoFriction {}
start:
  tip: [0.47, 0.35]
  elbow_sign: -1
duration: 10.0
