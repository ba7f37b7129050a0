"""Pose helpers of the teleoperator: 7-vectors `x, y, z, qw, qx, qy, qz` (the Flexiv and dataset order).

The arithmetic itself lives in the robot's `pose` module (one w-first convention, one set of quaternion
formulas for both devices); this module adds what the teleoperator's configuration needs. `split` /
`join` convert to and from SciPy rotations for set-up-time work; the per-step paths (safety pipeline,
mounting, sim tracker) use the float quaternion functions, which are 10x cheaper.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import join as join_quat
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import quat, quat_apply, quat_mul, to_rotation, with_rotation

IDENTITY_POSE = np.array([0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0])


def split(pose: np.ndarray) -> tuple[np.ndarray, Rotation]:
    """(position (3,), rotation) of a w-first pose 7-vector."""
    pose = np.asarray(pose, dtype=np.float64)
    return pose[:3].copy(), to_rotation(pose)


def join(position: np.ndarray, rotation: Rotation) -> np.ndarray:
    """A w-first pose 7-vector with qw >= 0 (one sign per orientation keeps recorded data continuous)."""
    return with_rotation(position, rotation)


def from_xyz_rpy(xyz: list[float], rpy_deg: list[float]) -> np.ndarray:
    """A pose from a translation and fixed-axis roll-pitch-yaw in degrees (how configs state transforms)."""
    return join(np.asarray(xyz, dtype=np.float64), Rotation.from_euler("xyz", rpy_deg, degrees=True))


def compose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b: the pose b expressed in a's parent frame."""
    qa = quat(a)
    return join_quat(a[:3] + quat_apply(qa, b[:3]), quat_mul(qa, quat(b)))
