# sine_wall.yaml with the task frame estimated from measurements only (docs/model.md §7.2,
# systems/task_frame.py): n̂ from the measured contact force, unwrapped and low-passed
# at 5 Hz, the approach normal [-1.0, 0.0] (the contour's at the start) until |F| > 3 N.
# Everything else is sine_wall.yaml's (tests/test_scenario.py holds the two together).
wall:
  contour: !SineWall
    amplitude: 0.005
    wavelength: 0.2
start:
  tip: [0.47, 0.35]
  elbow_sign: -1
controller:
  frame: !EstimatedFrame
    approach_normal: [-1.0, 0.0]
duration: 10.0
