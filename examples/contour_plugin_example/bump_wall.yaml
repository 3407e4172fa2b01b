# The example plug-in's controller on its own contour: the thesis's references (10 N into
# the wall, 5 cm along it at 1 cm/s) on the thesis wall x = 0.5 m with a 1 cm bump.
wall:
  contour: !BumpWall {}
controller: !ForcePITangentPDParameters {}
feedforward: !NoFeedforward {}
start:
  tip: [0.47, 0.32]
  elbow_sign: -1
duration: 4.0
