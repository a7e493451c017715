"""Rotations between the body and world frames (Z-Y-X Euler angles: yaw, pitch, roll)."""

from __future__ import annotations

import numpy as np


def rotation_from_rpy(rpy: np.ndarray) -> np.ndarray:
    """The body-to-world rotation (3, 3) of roll, pitch, yaw (rad), Z-Y-X: Rz(yaw) Ry(pitch)
    Rx(roll)."""
    (cr, cp, cy), (sr, sp, sy) = np.cos(rpy), np.sin(rpy)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])  # fmt: skip
