# Where does the estimated task frame stop keeping contact? (issue 13)
#
# sine_wall (x = 0.5 + A·sin(2π·y / 0.2) m, solid at larger x) with its ripple's
# amplitude A swept, so its largest curvature A·(2π/0.2)² runs from 2 to 20 1/m (radii
# of 50 to 5 cm), at three sliding speeds; the known frame (the wall's normal at the
# measured tip) against the force estimate at 5 Hz, without contact friction and with
# μ = 0.2 (the estimate then corrected for the μ̂ = 0.2 it assumes).
#
#     contour sweep sweeps/frame_limits_ripple.yaml     # → out/frame_limits_ripple/
#
# The finding: docs/sweep_frame_limits.md ("On a ripple"); the limit itself is found on
# the filleted corner, sweeps/frame_limits.yaml.
scenario: sine_wall
common: ["duration=8"]
variants:
  known: ["controller.frame=!KnownFrame {}"]
  estimated: ["controller.frame=!EstimatedFrame {cutoff: 5}"]
  known_mu0.2: ["controller.frame=!KnownFrame {}", "wall.friction_coefficient=0.2"]
  estimated_mu0.2:
    - "controller.frame=!EstimatedFrame {cutoff: 5, assumed_friction: 0.2}"
    - "wall.friction_coefficient=0.2"
grid:
  wall.contour.amplitude: [0.002, 0.005, 0.01, 0.02]  # m
  references.cruise_speed: [0.01, 0.03, 0.05]  # m/s
plot: {x: wall.contour.amplitude, y: "force_error_rms [N]", log_y: true}
