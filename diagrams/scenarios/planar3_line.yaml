# The shipped 3-link planar arm (urdf/planar_3link.urdf, docs/model.md §11) on the
# thesis line and move of thesis_ch3, in a horizontal plane: the hybrid controller, its
# chapter 3 gains and constant k_V = k_F = 1.5. The third joint is redundant: the null
# space is damped (null_damping) and sprung to the start posture.
arm: !UrdfArm
  path: planar_3link.urdf
  plane: horizontal
  posture: [0.2, -1.2, -0.8]
  posture_stiffness: 5.0
  null_damping: 1.0
friction: !NoFriction {}
start:
  tip: [0.47, 0.35]
  elbow_sign: -1
duration: 10.0
