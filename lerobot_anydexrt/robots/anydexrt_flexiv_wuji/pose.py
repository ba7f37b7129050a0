"""TCP pose arithmetic in the Flexiv order [x, y, z, qw, qx, qy, qz] (metres, unit quaternion).

One velocity-limited step rule is shared by the robot's command limiter and the mock arm's simulation,
so "the command moves at most v·dt" and "the simulated TCP follows at most v·dt" mean the same thing.

The per-step rules run several times in every 100 Hz loop step (teleop safety, robot limiter, mock arm),
so they use the closed-form quaternion formulas below on plain floats: a SciPy `Rotation` costs
20-100 µs to build on loaded cores, which made rotations most of the loop's overhead. SciPy stays the
reference in the tests and for the set-up-time conversions (`to_rotation`, `with_rotation`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial.transform import Rotation

# A quaternion shorter than this carries no orientation (a zeroed or garbage command).
MIN_QUAT_NORM = 1e-6
# Below this rotation angle (rad) the series forms of the rotation-vector maps are exact to float64.
_SMALL_ANGLE = 1e-6


def to_rotation(pose: np.ndarray) -> Rotation:
    """The orientation of a w-first pose as a SciPy rotation (SciPy is x-y-z-w)."""
    qw, qx, qy, qz = pose[3:7]
    return Rotation.from_quat([qx, qy, qz, qw])


def with_rotation(position: np.ndarray, rotation: Rotation) -> np.ndarray:
    """A w-first pose from a position and a rotation, with qw >= 0 so equal poses compare equal."""
    qx, qy, qz, qw = rotation.as_quat()
    return join(position, (qw, qx, qy, qz))


def join(position: np.ndarray, quat: tuple[float, float, float, float]) -> np.ndarray:
    """A w-first pose 7-vector from a position and a unit quaternion (w, x, y, z), sign-fixed to qw >= 0."""
    w, x, y, z = quat
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    p = position
    return np.array([p[0], p[1], p[2], w, x, y, z], dtype=float)


def quat(pose: np.ndarray) -> tuple[float, float, float, float]:
    """The (w, x, y, z) quaternion of a pose as plain floats."""
    return tuple(pose[3:7].tolist())  # type: ignore[return-value]


def quat_mul(a: tuple[float, ...], b: tuple[float, ...]) -> tuple[float, float, float, float]:
    """Hamilton product a * b (rotation b first, then a)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_inv(q: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The inverse of a unit quaternion."""
    w, x, y, z = q
    return (w, -x, -y, -z)


def quat_to_rotvec(q: tuple[float, ...]) -> tuple[float, float, float]:
    """The rotation vector (shortest rotation, angle in [0, pi]) of a unit quaternion."""
    w, x, y, z = q
    if w < 0:
        w, x, y, z = -w, -x, -y, -z
    s = math.sqrt(x * x + y * y + z * z)
    angle = 2.0 * math.atan2(s, w)
    scale = 2.0 / w if angle < _SMALL_ANGLE else angle / s
    return (x * scale, y * scale, z * scale)


def quat_from_rotvec(v: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The unit quaternion of a rotation vector."""
    x, y, z = v
    angle = math.sqrt(x * x + y * y + z * z)
    if not math.isfinite(angle):  # propagate like numpy would, so callers' finiteness checks catch it
        return (math.nan, math.nan, math.nan, math.nan)
    scale = 0.5 - angle * angle / 48.0 if angle < _SMALL_ANGLE else math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), x * scale, y * scale, z * scale)


def quat_apply(q: tuple[float, ...], v: np.ndarray) -> np.ndarray:
    """Rotate the 3-vector v by the unit quaternion q."""
    w, x, y, z = q
    vx, vy, vz = float(v[0]), float(v[1]), float(v[2])
    # v' = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z)
    cx, cy, cz = y * vz - z * vy, z * vx - x * vz, x * vy - y * vx
    return np.array(
        [
            vx + 2.0 * (w * cx + y * cz - z * cy),
            vy + 2.0 * (w * cy + z * cx - x * cz),
            vz + 2.0 * (w * cz + x * cy - y * cx),
        ]
    )


def normalized(pose: np.ndarray) -> np.ndarray | None:
    """The pose with a unit quaternion, or None when the quaternion is (near) zero or not finite."""
    w, x, y, z = quat(pose)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not math.isfinite(norm) or norm < MIN_QUAT_NORM:
        return None
    return join(pose[:3], (w / norm, x / norm, y / norm, z / norm))


def rotation_delta(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Rotation vector (3,) that turns `current`'s orientation into `target`'s, in the base frame."""
    return np.array(quat_to_rotvec(quat_mul(quat(target), quat_inv(quat(current)))))


def step_toward(current: np.ndarray, target: np.ndarray, max_distance: float, max_angle: float) -> np.ndarray:
    """Move from `current` toward `target` by at most `max_distance` metres and `max_angle` radians.

    Translation moves along the straight line, orientation along the shortest rotation; each part is
    capped on its own, so a pure rotation is not slowed by the translation limit.
    """
    offset = target[:3] - current[:3]
    distance = math.sqrt(float(offset @ offset))
    position = target[:3] if distance <= max_distance else current[:3] + offset * (max_distance / distance)
    q_current = quat(current)
    rx, ry, rz = quat_to_rotvec(quat_mul(quat(target), quat_inv(q_current)))
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle > max_angle:
        k = max_angle / angle
        rx, ry, rz = rx * k, ry * k, rz * k
    return join(position, quat_mul(quat_from_rotvec((rx, ry, rz)), q_current))


# The tool pointing down (rotation by pi about y): a hand on an arm working on a table, the mock arm's home.
TOOL_DOWN_QUAT = (0.0, 0.0, 1.0, 0.0)


class Hemisphere:
    """Keeps the quaternions of a pose stream in one hemisphere: q and -q are one orientation, and a stream
    that picks `qw >= 0` flips sign whenever qw crosses 0 (around the tool-down pose, all the time).

    Each pose takes the sign nearer the previous one (dot >= 0), the first the sign nearer `reference`; so
    consecutive frames never flip, and a session starts on the same side as every other.
    """

    def __init__(self, reference: tuple[float, float, float, float] = TOOL_DOWN_QUAT):
        self.reference = reference
        self._previous = reference

    def reset(self) -> None:
        """A new session: the next pose is signed by the reference again."""
        self._previous = self.reference

    def keep(self, pose: np.ndarray) -> np.ndarray:
        """`pose` (7,) with its quaternion's sign continuing the stream (a copy when it flips)."""
        q = quat(pose)
        if sum(a * b for a, b in zip(q, self._previous, strict=True)) < 0.0:
            pose = np.concatenate([pose[:3], -pose[3:7]])
            q = quat(pose)
        if all(math.isfinite(v) for v in q):  # a garbage pose must not steer the ones after it
            self._previous = q
        return pose
