"""Diagrams of the contour-tracking model: wiring, scenarios, running and plotting."""
