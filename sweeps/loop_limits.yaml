# Where does each controller stop working in a real loop? (issue 26)
#
# Every built-in controller at its tuned gains (diagrams/controllers.yaml, the
# benchmark's names) on the thesis line (thesis_ch3) and on the convex disc (circle_
# convex.yaml's contour and start: R = 0.1 m centred at (0.6, 0.3) m), through
# computation delay d = 0-3 samples (T = 2 ms) × actuator bandwidth f_c (0 = ideal,
# 200, 50, 20 Hz), and encoder counts N (0 = exact, 2^18, 2^14, 2^12 per rev); the
# joint velocity stays exact (loop.velocity_cutoff = 0), so the encoder axis shows the
# quantised angle alone. docs/model.md §21.
#
# The reduction: the full grid is 4 controllers × 2 contours × 64 points = 512 runs,
# and a 200 Hz lag makes a run ~6× an ideal one (12 s against 2 s on the shared
# cores). `slices` keeps the delay × bandwidth plane whole (16 points) and the encoder
# axis alone (3): 19 points, 152 runs, ~25 min on 2 workers. Each axis alone is a row,
# a column or the slice, so each first break along an axis is found; not run: the
# encoders together with a delay or a lag.
# Each run is shortened to 4 s (from 10 s): the tool touches within 0.5 s, the
# bouncing ends and the statistics window opens by ~1 s, and 4 s leaves 3 s of it (the
# 1 s ramp and 2 s of the 1 cm/s cruise), so a lost contact (lift-offs after the
# bouncing), a divergence and the steady force error all show; what 4 s cannot show
# is a slow drift that takes longer than 3 s to lift the tool off.
#
#     contour sweep sweeps/loop_limits.yaml          # → out/loop_limits/
#     contour study-loop-limits out/loop_limits      # → docs/sweep_loop_limits.md
scenario: thesis_ch3
common: ["duration=4"]
controllers: [hybrid, impedance, admittance, parallel]
variants:
  line: []
  disc:
    - "wall.contour=!Circle {centre: [0.6, 0.3], radius: 0.1, solid: disc, start_angle: 3.141592653589793}"
    - "start.tip=[0.47, 0.3]"
grid:
  loop.delay_samples: [0, 1, 2, 3]  # samples of 2 ms
  loop.actuator_bandwidth: [0, 200, 50, 20]  # Hz; 0 = ideal
  loop.encoder_counts: [0, 262144, 16384, 4096]  # counts/rev; 0 = exact
slices:  # the delay × bandwidth plane, and the encoder axis alone
  - [loop.delay_samples, loop.actuator_bandwidth]
  - [loop.encoder_counts]
plot: {x: loop.delay_samples, y: "force_error_rms [N]", log_y: true}
