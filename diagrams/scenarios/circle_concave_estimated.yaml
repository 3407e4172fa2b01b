# circle_concave.yaml with the task frame estimated from measurements only (docs/model.md §7.2,
# systems/task_frame.py): n̂ from the measured contact force, unwrapped and low-passed
# at 5 Hz, the approach normal [-1.0, 0.0] (the contour's at the start) until |F| > 3 N.
# Everything else is circle_concave.yaml's (tests/test_scenario.py holds the two together).
wall:
  contour: !Circle
    centre: [0.4, 0.3]
    radius: 0.1
    solid: hole
    start_angle: 0.0
start:
  tip: [0.47, 0.3]
  elbow_sign: -1
controller:
  frame: !EstimatedFrame
    approach_normal: [-1.0, 0.0]
duration: 10.0
