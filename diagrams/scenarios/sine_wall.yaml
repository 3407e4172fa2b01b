# A rippled wall (docs/model.md §6.4): chapter 3's experiment (constant k_V = k_F = 1.5, the
# calibrated friction and derivative filter) on x = 0.5 + 0.005·sin(2π·y / 0.2) m, the
# solid at larger x: the thesis wall with a 5 mm ripple of 20 cm wavelength (slopes up
# to 9°). s is the arc length from (0.5, 0). The tool starts where thesis_ch3's does,
# 3 cm off, elbow at q2 < 0; the known frame (the wall's normal at the measured tip).
wall:
  contour: !SineWall
    amplitude: 0.005
    wavelength: 0.2
start:
  tip: [0.47, 0.35]
  elbow_sign: -1
duration: 10.0
