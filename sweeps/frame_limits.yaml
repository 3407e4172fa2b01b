# Where does the estimated task frame stop keeping contact? (issue 13)
#
# corner_fillet (up x = 0.5 m, then right along y = 0.35 m, the convex corner rounded)
# with the fillet radius swept from 2 cm down to 1 mm (curvature 50 to 1000 1/m) at four
# sliding speeds, under five controllers: the known frame (the contour's normal at the
# measured tip); the force estimate at 5 Hz and at 10 Hz; and the known frame and the
# 5 Hz estimate with contact friction μ = 0.2 (the estimate corrected for the μ̂ = 0.2 it
# assumes). Everything else is corner_fillet.yaml's.
#
#     contour sweep sweeps/frame_limits.yaml     # → out/frame_limits/
#
# The finding: docs/sweep_frame_limits.md.
scenario: corner_fillet
common: []
variants:
  known: ["controller.frame=!KnownFrame {}"]
  estimated: ["controller.frame=!EstimatedFrame {cutoff: 5}"]
  estimated_10Hz: ["controller.frame=!EstimatedFrame {cutoff: 10}"]
  known_mu0.2: ["controller.frame=!KnownFrame {}", "wall.friction_coefficient=0.2"]
  estimated_mu0.2:
    - "controller.frame=!EstimatedFrame {cutoff: 5, assumed_friction: 0.2}"
    - "wall.friction_coefficient=0.2"
grid:
  wall.contour.fillet_radius: [0.02, 0.01, 0.005, 0.002, 0.001]  # m
  references.cruise_speed: [0.01, 0.02, 0.03, 0.05]  # m/s
plot: {x: wall.contour.fillet_radius, y: "normal_angle_error_max [deg]", log_x: true, log_y: true}
