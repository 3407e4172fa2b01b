# The shipped 3-link planar arm (urdf/planar_3link.urdf, docs/model.md §17) on the
# thesis line and move of thesis_ch3, in a horizontal plane: the hybrid controller, its
# chapter 3 gains and constant k_V = k_F = 1.5, except k_Pv. The third joint is
# redundant: the null space is damped (null_damping) and sprung to the start posture.
#
# k_Pv = 200 N·s/m, not Table 3.2.2's 1000: the sampled velocity loop adds
# k_Pv·T·(J M⁻¹ Jᵀ)_tt to the tip's speed per unit error each sample, and it is stable
# only below 2 (docs/model.md §17.5). On the thesis SCARA that is 1.84 at the start;
# on this lighter arm the tip's inverse mass J M⁻¹ Jᵀ reaches 2.4 kg⁻¹, so 1000 gives
# 4.8: a 250 Hz limit cycle with the torques at their limits and the tool bouncing off
# the wall. 200 gives at most 0.96.
arm: !UrdfArm
  path: planar_3link.urdf
  plane: horizontal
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
