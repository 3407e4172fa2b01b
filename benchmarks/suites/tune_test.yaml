# contour tune's held-out suite (default.yaml's tuning.test): contours, frictions and a
# force reference the training never saw.
cases:
  fillet: {scenario: corner_fillet}
  disc_contact: {scenario: circle_convex, overrides: ["wall.friction_coefficient=0.2"]}
  line_sine:
    scenario: thesis_ch3
    overrides: ["references.force_profile=!ForceSine {amplitude: 2.0, frequency: 0.5, start: 3.0}"]
controllers: [hybrid_fuzzy]
