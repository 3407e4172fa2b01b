"""The arm's model files, installed with the package so they are found from anywhere."""

from pathlib import Path

SCARA_ARM_URDF = Path(__file__).with_name("scara_arm.urdf")
PLANAR_3LINK_URDF = Path(__file__).with_name("planar_3link.urdf")
