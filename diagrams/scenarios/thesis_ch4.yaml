# Thesis chapter 4: as chapter 3, but the feedforward gains are tuned online by the fuzzy
# rule base (eq. 4.1-4.3, Tables 4.1-4.3), starting from k_V = k_F = 1 (figure 4.8).
# Start pose, duration and simulator are those of thesis_ch3.yaml.
feedforward: !FuzzyTunerParameters {}
start:
  tip: [0.47, 0.2]
  elbow_sign: 1
duration: 10.0
