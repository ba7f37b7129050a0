"""Pose helpers: 7-vectors `x, y, z, qw, qx, qy, qz` (the Flexiv and dataset order) <-> SciPy rotations.

SciPy orders quaternions x-y-z-w; every conversion goes through these two functions so the w-first
convention of the action keys is handled in exactly one place.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def split(pose: np.ndarray) -> tuple[np.ndarray, Rotation]:
    """(position (3,), rotation) of a w-first pose 7-vector."""
    pose = np.asarray(pose, dtype=np.float64)
    return pose[:3].copy(), Rotation.from_quat(pose[[4, 5, 6, 3]])


def join(position: np.ndarray, rotation: Rotation) -> np.ndarray:
    """A w-first pose 7-vector with qw >= 0 (one sign per orientation keeps recorded data continuous)."""
    x, y, z, w = rotation.as_quat()
    quat = np.array([w, x, y, z])
    if quat[0] < 0:
        quat = -quat
    return np.concatenate([np.asarray(position, dtype=np.float64), quat])


def from_xyz_rpy(xyz: list[float], rpy_deg: list[float]) -> np.ndarray:
    """A pose from a translation and fixed-axis roll-pitch-yaw in degrees (how configs state transforms)."""
    return join(np.asarray(xyz, dtype=np.float64), Rotation.from_euler("xyz", rpy_deg, degrees=True))


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b: the pose b expressed in a's parent frame."""
    pa, ra = split(a)
    pb, rb = split(b)
    return join(pa + ra.apply(pb), ra * rb)
