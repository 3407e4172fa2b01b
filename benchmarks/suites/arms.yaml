# The arm axis of the benchmark (issue 25): every controller of diagrams/controllers.yaml
# on the thesis SCARA and on the 3-link planar arm (urdf/planar_3link.urdf, docs/model.md
# §17), each on the thesis line and on the disc; the 3-link arm also in a vertical plane
# (gravity compensated from the plant). 6 cases × 7 controllers = 42 runs of 10 s.
#
#     contour benchmark benchmarks/suites/arms.yaml    # → out/benchmark/arms/
#
# A suite of its own, not cases of default.yaml: there every case runs under 12
# combinations of friction, force and sensor, and the joints' Coulomb friction of the
# thesis is the SCARA's (refused on a URDF arm, docs/model.md §17.7 A3).
#
# The 3-link scenarios take k_Pv = 200 N·s/m (docs/model.md §17.5), but a controller's
# overrides replace the scenario's controller, and the gains of controllers.yaml were
# tuned on the SCARA. Measured (pydrake 1.51.1): on the 3-link arm hybrid_fuzzy,
# hybrid_constant and hybrid_none keep contact in all four cases (F error RMS 0.09-0.10,
# 1.66, 3.34 N); the tuned hybrid (k_Pv = 620: k_Pv·T·(J M⁻¹ Jᵀ)_tt ≈ 3 > 2) and
# admittance lose contact in all four, parallel in three, impedance in the two vertical
# ones (torques chattering at the limits, Γ_τ ~ 1e5-1e6 N·m). Those gains are the
# SCARA's; the 3-link arm's have not been tuned (contour tune runs the SCARA).
cases:
  scara_line: {scenario: thesis_ch3}
  scara_disc: {scenario: circle_convex}
  planar3_line: {scenario: planar3_line}
  planar3_disc: {scenario: planar3_disc}
  planar3_line_vertical: {scenario: planar3_line_vertical}
  planar3_disc_vertical: {scenario: planar3_disc_vertical}
controllers:
  - hybrid_fuzzy
  - hybrid_constant
  - hybrid_none
  - hybrid
  - impedance
  - admittance
  - parallel
