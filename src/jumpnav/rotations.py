"""Angles and rotations, one definition each: wrapping, ZYX Euler angles (roll, pitch, yaw) of
rotation matrices and of MuJoCo's (w, x, y, z) quaternions.

Conventions: right-handed frames, x forward, y left, z up; R = Rz(yaw) Ry(pitch) Rx(roll);
pitch about +y, nose down positive (REP-103).
"""

from __future__ import annotations

import math

import numpy as np


def wrap_angle(a):
    """``a`` [rad] wrapped into [-pi, pi); a float for a float, an array for an array."""
    if isinstance(a, (float, int)):
        return (a + math.pi) % (2 * math.pi) - math.pi
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def rotation_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def rpy_from_rotation(R: np.ndarray) -> np.ndarray:
    """(roll, pitch, yaw) [rad] of a rotation matrix, the inverse of :func:`rotation_rpy`."""
    (r00, _, _), (r10, _, _), (r20, r21, r22) = np.asarray(R).tolist()
    return np.array([math.atan2(r21, r22), -math.asin(max(-1.0, min(1.0, r20))), math.atan2(r10, r00)])


def yaw_from_quat(wxyz) -> float:
    """Yaw [rad] of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in wxyz)
    return math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))


def pitch_from_quat(wxyz) -> float:
    """Pitch [rad] of a (w, x, y, z) quaternion."""
    w, x, y, z = (float(v) for v in wxyz)
    return math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))


def roll_pitch_from_quats(wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(roll, pitch) [rad] of (n, 4) (w, x, y, z) quaternions."""
    w, x, y, z = np.asarray(wxyz, float).T
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch
