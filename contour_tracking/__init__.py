"""contour_tracking: a Drake reproduction of robotic contour tracking with fuzzy online
tuning of feedforward gains (Bahçeci, 2013), and a platform for force-control research.

The installed package holds the repository's top-level folders under one name:
`contour_tracking.systems` (the LeafSystems), `contour_tracking.diagrams` (the diagram
core, the studies and the CLI) and `contour_tracking.urdf` (the arm's URDF)."""
