"""Closed-form kinematics of the planar two-link arm (thesis eq. 3.2.18-3.2.19).

q1 is the base angle from the world +x axis, q2 the elbow angle relative to link 1.
The joint angles may be floats, numpy arrays or pydrake.symbolic Expressions: floats
take scalar `math` (the controller's per-sample Python path), arrays numpy (whole logs
at once), Expressions build the wall's law that Drake evaluates in C++
(systems/wall_contact.py).
"""

import math

import numpy as np
from pydrake import symbolic


def _link_vectors(q1: float, q2: float, l1: float, l2: float) -> tuple[float, float, float, float]:
    """(l1·cos q1, l1·sin q1, l2·cos(q1+q2), l2·sin(q1+q2)): each link as a vector [m]."""
    q12 = q1 + q2
    if isinstance(q12, symbolic.Expression):
        sin, cos = symbolic.sin, symbolic.cos
    elif isinstance(q12, np.ndarray):
        sin, cos = np.sin, np.cos
    else:
        sin, cos = math.sin, math.cos
    return (l1 * cos(q1), l1 * sin(q1), l2 * cos(q12), l2 * sin(q12))


def tool_tip_position(q1: float, q2: float, l1: float, l2: float) -> tuple[float, float]:
    """Tool-tip position (x, y) [m] in the world frame (eq. 3.2.18)."""
    return tool_tip_position_and_jacobian(q1, q2, l1, l2)[0]


def tool_tip_jacobian(
    q1: float, q2: float, l1: float, l2: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """J_M(q): rows (d x/d q, d y/d q), so that (V_ex, V_ey) = J_M q̇ (eq. 3.2.19)."""
    return tool_tip_position_and_jacobian(q1, q2, l1, l2)[1]


def tool_tip_position_and_jacobian(
    q1: float, q2: float, l1: float, l2: float
) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
    """((x, y), J_M) from one evaluation of the sines and cosines (eq. 3.2.18-3.2.19)."""
    x1, y1, x2, y2 = _link_vectors(q1, q2, l1, l2)
    return (x1 + x2, y1 + y2), ((-y1 - y2, -y2), (x1 + x2, x2))


def tool_tip_velocity(
    J: tuple[tuple[float, float], tuple[float, float]], v1: float, v2: float
) -> tuple[float, float]:
    """(V_ex, V_ey) = J_M q̇ [m/s]."""
    return (J[0][0] * v1 + J[0][1] * v2, J[1][0] * v1 + J[1][1] * v2)


def jacobian_transpose_times(J, fx: float, fy: float) -> tuple:
    """J_Mᵀ F: the joint torques [N·m] that balance a Cartesian tip force F [N]; J has
    two rows of any number of columns (one per joint)."""
    return tuple(a * fx + b * fy for a, b in zip(J[0], J[1], strict=True))


def inverse_kinematics(
    x: float, y: float, l1: float, l2: float, elbow_sign: int = 1
) -> tuple[float, float]:
    """Joint angles (q1, q2) [rad] that put the tool tip at (x, y).

    elbow_sign = +1 gives q2 > 0 (elbow turned counter-clockwise), -1 gives q2 < 0.
    Raises ValueError when (x, y) lies outside the annulus the arm can reach.
    """
    r2 = x * x + y * y
    c2 = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if not -1.0 <= c2 <= 1.0:
        r = math.sqrt(r2)
        raise ValueError(
            f"tool tip ({x}, {y}) is {r:.4f} m from the base; the arm reaches only "
            f"{abs(l1 - l2):.4f} m to {l1 + l2:.4f} m"
        )
    q2 = math.copysign(math.acos(c2), elbow_sign)
    q1 = math.atan2(y, x) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
    return (q1, q2)
