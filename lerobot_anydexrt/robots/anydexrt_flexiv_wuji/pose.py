"""TCP pose arithmetic in the Flexiv order [x, y, z, qw, qx, qy, qz] (metres, unit quaternion).

One velocity-limited step rule is shared by the robot's command limiter and the mock arm's simulation,
so "the command moves at most v·dt" and "the simulated TCP follows at most v·dt" mean the same thing.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

# A quaternion shorter than this carries no orientation (a zeroed or garbage command).
MIN_QUAT_NORM = 1e-6


def to_rotation(pose: np.ndarray) -> Rotation:
    """The orientation of a w-first pose as a SciPy rotation (SciPy is x-y-z-w)."""
    qw, qx, qy, qz = pose[3:7]
    return Rotation.from_quat([qx, qy, qz, qw])


def with_rotation(position: np.ndarray, rotation: Rotation) -> np.ndarray:
    """A w-first pose from a position and a rotation, with qw >= 0 so equal poses compare equal."""
    qx, qy, qz, qw = rotation.as_quat()
    quat = np.array([qw, qx, qy, qz])
    if quat[0] < 0:
        quat = -quat
    return np.concatenate([np.asarray(position, dtype=float), quat])


def normalized(pose: np.ndarray) -> np.ndarray | None:
    """The pose with a unit quaternion, or None when the quaternion is (near) zero."""
    norm = float(np.linalg.norm(pose[3:7]))
    if not np.isfinite(norm) or norm < MIN_QUAT_NORM:
        return None
    return with_rotation(pose[:3], to_rotation(pose))


def rotation_delta(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) that turns `current`'s orientation into `target`'s, in the base frame."""
    return (to_rotation(target) * to_rotation(current).inv()).as_rotvec()


def step_toward(current: np.ndarray, target: np.ndarray, max_distance: float, max_angle: float) -> np.ndarray:
    """Move from `current` toward `target` by at most `max_distance` metres and `max_angle` radians.

    Translation moves along the straight line, orientation along the shortest rotation; each part is
    capped on its own, so a pure rotation is not slowed by the translation limit.
    """
    offset = target[:3] - current[:3]
    distance = float(np.linalg.norm(offset))
    position = target[:3] if distance <= max_distance else current[:3] + offset * (max_distance / distance)
    rotvec = rotation_delta(current, target)
    angle = float(np.linalg.norm(rotvec))
    if angle > max_angle:
        rotvec = rotvec * (max_angle / angle)
    return with_rotation(position, Rotation.from_rotvec(rotvec) * to_rotation(current))
