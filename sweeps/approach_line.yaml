# First contact through the guarded approach on the line (thesis_line_guarded): the approach speed
# from 2 to 50 mm/s against every built-in controller (docs/model.md §16). Issue 27's
# targets: at <= 1 cm/s the hybrid and parallel controllers reach contact with an
# impact peak <= 20 N, no lift-off, and settle within ±5 % in <= 0.5 s.
#
#     contour sweep sweeps/approach_line.yaml     # → out/approach_line/
scenario: thesis_line_guarded
common: ["duration=5"]
variants:
  hybrid: []
  impedance: ["controller=!ImpedanceControllerParameters {}", "feedforward=!NoFeedforward {}"]
  admittance: ["controller=!AdmittanceControllerParameters {}", "feedforward=!NoFeedforward {}"]
  parallel: ["controller=!ParallelControllerParameters {}", "feedforward=!NoFeedforward {}"]
grid:
  approach.speed: [0.002, 0.005, 0.01, 0.02, 0.05]  # m/s
plot: {x: approach.speed, y: "impact_peak [N]", log_x: true, log_y: true}
