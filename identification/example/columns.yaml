# The column map of identification/example/arm_log.csv (docs/howto/identify.md; the
# format: docs/model.md §20.1). The CSV is the project's own simulated log of
# identification/excitation.yaml with the true parameters of make_csv.py's TRUTH, written
# as another rig might log it, by
#     .venv/bin/python identification/example/make_csv.py identification/example/arm_log.csv
# Time in ms (unit ms), angles in degrees (unit deg), torques in mN·m (unit N·m with
# scale 0.001: the value times the scale is in the unit), force in N.
- {name: t, column: time_ms, unit: ms}
- {name: q1, column: shoulder_deg, unit: deg}
- {name: q2, column: elbow_deg, unit: deg}
- {name: tau1, column: shoulder_mNm, unit: N·m, scale: 0.001}
- {name: tau2, column: elbow_mNm, unit: N·m, scale: 0.001}
- {name: Fx, column: fx_N, unit: N}
- {name: Fy, column: fy_N, unit: N}
