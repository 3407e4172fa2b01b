"""An example plug-in: importing it registers its controller and its contour, with the
same lines a built-in uses (contour_tracking/systems/choices.py)."""

from contour_plugin_example.bump_wall import BumpWall
from contour_plugin_example.force_pi import ForcePITangentPD, ForcePITangentPDParameters

__all__ = ["BumpWall", "ForcePITangentPD", "ForcePITangentPDParameters"]
