# First contact through the guarded approach on the line (thesis_line_guarded): the approach speed
# from 2 to 50 mm/s against every built-in controller (docs/model.md §18). Issue 27's
# targets: at <= 1 cm/s the hybrid and parallel controllers reach contact with an
# impact peak <= 20 N, no lift-off, and settle within ±5 % in <= 0.5 s.
#
#     contour study-approach     # both sweeps → docs/sweep_approach.md
#     contour sweep sweeps/approach_line.yaml     # → out/approach_line/
scenario: thesis_line_guarded
common: ["duration=8"]  # 2 mm/s: first contact near 4.6 s
variants:
  hybrid: []  # thesis table 3.2.2: k_If = 0
  hybrid_kIf20: ["controller.k_If=20"]  # a force integral (docs/sweep_approach.md)
  impedance: ["controller=!ImpedanceControllerParameters {}", "feedforward=!NoFeedforward {}"]
  admittance: ["controller=!AdmittanceControllerParameters {}", "feedforward=!NoFeedforward {}"]
  parallel: ["controller=!ParallelControllerParameters {}", "feedforward=!NoFeedforward {}"]
  parallel_kIF20:
    - "controller=!ParallelControllerParameters {force_integral: 20}"
    - "feedforward=!NoFeedforward {}"
grid:
  approach.speed: [0.002, 0.005, 0.01, 0.02, 0.05]  # m/s
plot: {x: approach.speed, y: "impact_peak [N]", log_x: true, log_y: true}
