# inclined_line.yaml with the task frame estimated from measurements only (docs/model.md §7.2,
# systems/task_frame.py): n̂ from the measured contact force, unwrapped and low-passed
# at 5 Hz, the approach normal (−cos 30°, sin 30°) (the wall's) until |F| > 3 N.
# Everything else is inclined_line.yaml's (tests/test_scenario.py holds the two together).
wall:
  line: !PointNormalLine
    point: [0.5, 0.35]
    normal: [-0.8660254037844386, 0.5]
start:
  tip: [0.47401923788646686, 0.365]
  elbow_sign: -1
controller:
  frame: !EstimatedFrame
    approach_normal: [-0.8660254037844386, 0.5]
duration: 10.0
