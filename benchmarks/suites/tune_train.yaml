# contour tune's training suite (named by default.yaml's tuning.train): the thesis line
# and the convex disc, with the joints' friction, constant force, ideal sensor.
cases:
  line: {scenario: thesis_ch3}
  disc: {scenario: circle_convex}
controllers: [hybrid_fuzzy]             # unused by tune: it tunes every registered one
