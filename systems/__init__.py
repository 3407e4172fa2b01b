"""Drake systems of the contour-tracking model: arm, wall, friction, controller, tuners."""
