# A two-controller benchmark with the plug-in's controller in it by its registry name.
#     contour benchmark examples/contour_plugin_example/suite.yaml
cases:
  line: {scenario: thesis_ch3, overrides: ["duration=3"]}
  bump:
    scenario: thesis_ch3
    overrides: ["duration=3", "wall.contour=!BumpWall {}", "start.tip=[0.47, 0.32]"]
controllers:
  - force_pi_tangent_pd
  - parallel
