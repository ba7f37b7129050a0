"""Pure safety rules applied to every command before it reaches a backend.

Kept apart from the robot class so each rule can be tested with plain arrays: non-finite values are
replaced by the last command, joints are clamped to the hand model's limits, to the joint velocity limit
relative to the previous command and (optionally) to `max_relative_target` around the measured position,
and the TCP target is clamped to the workspace box and to the TCP velocity limits relative to the
previous command.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import normalized, step_toward


def hold_nonfinite(values: np.ndarray, previous: np.ndarray) -> tuple[np.ndarray, bool]:
    """`values` with every NaN / inf replaced by `previous`; also whether anything was replaced."""
    bad = ~np.isfinite(values)
    return np.where(bad, previous, values), bool(bad.any())


def clamp_joints(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Joint targets inside the model's limits."""
    return np.clip(q, lower, upper)


def relative_caps(max_relative_target: float | dict[str, float] | None, keys: Sequence[str]) -> np.ndarray | None:
    """`max_relative_target` as one cap per key (inf: uncapped), or None when it is not set.

    A dict may name any subset of `keys` (e.g. `{"hand.right_finger1_joint1.pos": 0.1}`).
    """
    if max_relative_target is None:
        return None
    if isinstance(max_relative_target, dict):
        unknown = sorted(set(max_relative_target) - set(keys))
        if unknown:
            raise AnyDexRTError(
                f"max_relative_target names unknown keys {unknown}; use hand action keys such as {keys[0]!r}."
            )
        caps = np.array([float(max_relative_target.get(key, np.inf)) for key in keys])
    else:
        caps = np.full(len(keys), float(max_relative_target))
    if np.any(~(caps > 0)):
        raise AnyDexRTError(
            "max_relative_target must be positive; set it to a step size in radians, or leave it unset."
        )
    return caps


def limit_joint_step(q: np.ndarray, previous: np.ndarray, max_step: float) -> np.ndarray:
    """Joint targets at most `max_step` (the velocity limit times the time step) from the previous command."""
    return np.clip(q, previous - max_step, previous + max_step)  # exactly q when within reach


def cap_relative(q: np.ndarray, present: np.ndarray, caps: np.ndarray) -> np.ndarray:
    """Joint targets no further than `caps` from the measured positions (LeRobot's `max_relative_target`)."""
    return present + np.clip(q - present, -caps, caps)


def limit_tcp(
    target: np.ndarray,
    previous: np.ndarray,
    workspace_min: np.ndarray,
    workspace_max: np.ndarray,
    max_distance: float,
    max_angle: float,
) -> np.ndarray:
    """The TCP command to send for `target`, given the previous command.

    The orientation of a target whose quaternion is zero is held at the previous one; the position is
    clamped to the workspace box; the step from the previous command is capped to `max_distance` /
    `max_angle` (the velocity limits times the time step), so an arm starting outside the box is brought
    in at the limited speed instead of jumping.
    """
    pose = normalized(target)
    if pose is None:
        pose = np.concatenate([target[:3], previous[3:7]])
    pose[:3] = np.clip(pose[:3], workspace_min, workspace_max)
    return step_toward(previous, pose, max_distance, max_angle)
