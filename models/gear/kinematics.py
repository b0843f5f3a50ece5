"""Attitude conventions between the z-up frames of this model and aerospace Euler angles.

World W (x along the runway, y left, z up) and body B (x forward, y left, z up). Aerospace
angles keep their usual signs: roll ``phi`` > 0 right wing down, pitch ``theta`` > 0 nose up,
yaw ``psi`` > 0 nose right. Hence ``R_WB = Rz(-psi) Ry(-theta) Rx(phi)``.
"""

from __future__ import annotations

import numpy as np


def _rx(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _ry(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_euler(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """``R_WB`` (3, 3) from aerospace roll, pitch, yaw, rad."""
    return _rz(-yaw) @ _ry(-pitch) @ _rx(roll)


def euler_from_rotation(rotation: np.ndarray) -> np.ndarray:
    """Aerospace (roll, pitch, yaw) rad from ``R_WB`` (..., 3, 3); inverse of :func:`rotation_from_euler`."""
    r = np.asarray(rotation)
    roll = np.arctan2(r[..., 2, 1], r[..., 2, 2])
    pitch = np.arcsin(np.clip(r[..., 2, 0], -1.0, 1.0))
    yaw = -np.arctan2(r[..., 1, 0], r[..., 0, 0])
    return np.stack([roll, pitch, yaw], axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` over the last axis of (..., 3) arrays, broadcast; as ``np.cross`` (same products and differences)
    without its ~20 us of axis handling a call (speed: the observer takes thousands of small cross products)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def rotation_from_quaternion(quaternion: np.ndarray) -> np.ndarray:
    """``R_WB`` (..., 3, 3) from unit quaternions (..., 4) ordered (x, y, z, w)."""
    quaternion = np.asarray(quaternion, dtype=float)
    x, y, z, w = quaternion[..., 0], quaternion[..., 1], quaternion[..., 2], quaternion[..., 3]  # np.moveaxis ~10 us
    rotation = np.empty(x.shape + (3, 3))  # filled entry by entry: nested np.stack cost ~60 us a call (speed)
    rotation[..., 0, 0] = 1 - 2 * (y * y + z * z)
    rotation[..., 0, 1] = 2 * (x * y - z * w)
    rotation[..., 0, 2] = 2 * (x * z + y * w)
    rotation[..., 1, 0] = 2 * (x * y + z * w)
    rotation[..., 1, 1] = 1 - 2 * (x * x + z * z)
    rotation[..., 1, 2] = 2 * (y * z - x * w)
    rotation[..., 2, 0] = 2 * (x * z - y * w)
    rotation[..., 2, 1] = 2 * (y * z + x * w)
    rotation[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return rotation


def euler_from_quaternion(quaternion: np.ndarray) -> np.ndarray:
    """Aerospace (roll, pitch, yaw) rad (..., 3) from ``attitude`` quaternions (x, y, z, w)."""
    return euler_from_rotation(rotation_from_quaternion(quaternion))
