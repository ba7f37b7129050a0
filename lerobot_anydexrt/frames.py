"""The shared wrist-frame convention and the one geometric rule for fingertip local frames.

Human and robot hands are expressed in the same axes (metres):
x = palm normal toward the palm side, y toward the thumb, z from the wrist toward the middle finger.
Fingers are ordered thumb, index, middle, ring, pinky; a 4-finger robot hand takes the first four.

A fingertip's local frame is built from geometry only, identically for human keypoints and robot
forward kinematics, so that its axes mean the same on both sides (raw URDF tip frames are arbitrary):

- e1: distal direction, last joint -> tip;
- e3: the palmar (bending) side: the part of (last joint -> previous joint) orthogonal to e1 points to
  where the finger curls (negated when the finger is bent backwards); near a straight finger it blends
  into the palm normal's orthogonal part, so the frame rotates with the hand instead of falling back to
  a fixed sensor axis;
- e2 = e3 x e1.

Frames are returned as rotation matrices whose *columns* are (e1, e2, e3) in the hand frame, so a
vector v in the hand frame has local coordinates R^T v.
"""

from __future__ import annotations

import numpy as np
import torch

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")

# Bumped whenever the frame rule below changes: cached robot tables keyed on it are rebuilt, so old
# robot frames are never mixed with new human frames.
FRAME_RULE_VERSION = 2

# Below this bend angle between the last two segments, e3 blends towards the palm normal.
STRAIGHT_BLEND_RAD = np.deg2rad(10.0)
_EPS = 1e-9


def _orthogonal_part(v: torch.Tensor, unit: torch.Tensor) -> torch.Tensor:
    return v - (v * unit).sum(-1, keepdim=True) * unit


def _unit(v: torch.Tensor) -> torch.Tensor:
    return v / torch.linalg.norm(v, dim=-1, keepdim=True).clamp_min(_EPS)


def local_frames_torch(
    tip: torch.Tensor, last_joint: torch.Tensor, prev_joint: torch.Tensor, palm_normal: torch.Tensor
) -> torch.Tensor:
    """Local frames (..., 3, 3) from tip, last and previous joint positions and the palm normal (..., 3).

    Differentiable and batched over any leading dimensions (the inputs broadcast).
    """
    e1 = _unit(tip - last_joint)
    back = prev_joint - last_joint
    bend = _orthogonal_part(back, e1)
    bend_norm = torch.linalg.norm(bend, dim=-1, keepdim=True)
    back_norm = torch.linalg.norm(back, dim=-1, keepdim=True).clamp_min(_EPS)
    # sin of the bend angle; full weight on the bending direction above STRAIGHT_BLEND_RAD.
    weight = (bend_norm / back_norm / np.sin(STRAIGHT_BLEND_RAD)).clamp(0.0, 1.0)
    palm = _unit(_orthogonal_part(palm_normal.expand_as(e1), e1))
    # A finger bent backwards (hyperextended) still has its palmar side opposite the bend.
    side = torch.where((bend * palm).sum(-1, keepdim=True) < 0.0, -1.0, 1.0)
    e3 = _unit(weight * side * _unit(bend) + (1.0 - weight) * palm)
    e3 = _unit(_orthogonal_part(e3, e1))
    e2 = torch.linalg.cross(e3, e1)
    return torch.stack([e1, e2, e3], dim=-1)


def local_frames(tip, last_joint, prev_joint, palm_normal):
    """Same as `local_frames_torch`, accepting numpy arrays (returns numpy) or tensors (returns tensors)."""
    if isinstance(tip, torch.Tensor):
        return local_frames_torch(tip, last_joint, prev_joint, palm_normal)
    as_t = lambda a: torch.as_tensor(np.asarray(a, dtype=np.float64))  # noqa: E731
    out = local_frames_torch(as_t(tip), as_t(last_joint), as_t(prev_joint), as_t(palm_normal))
    return out.numpy()


def palm_normal_from_keypoints(keypoints: np.ndarray) -> np.ndarray:
    """Palm normal (..., 3) from MediaPipe keypoints (..., 21, 3): unit(cross(index MCP - wrist, pinky MCP - wrist))."""
    kp = np.asarray(keypoints, dtype=np.float64)
    n = np.cross(kp[..., 5, :] - kp[..., 0, :], kp[..., 17, :] - kp[..., 0, :])
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), _EPS)


# MediaPipe indices per finger: (tip, last joint, previous joint).
MEDIAPIPE_FRAME_POINTS: dict[str, tuple[int, int, int]] = {
    "thumb": (4, 3, 2),
    "index": (8, 7, 6),
    "middle": (12, 11, 10),
    "ring": (16, 15, 14),
    "pinky": (20, 19, 18),
}
MEDIAPIPE_TIPS: tuple[int, ...] = (4, 8, 12, 16, 20)


def frames_from_keypoints(keypoints: np.ndarray) -> np.ndarray:
    """Human fingertip local frames (..., 5, 3, 3) from MediaPipe keypoints (..., 21, 3)."""
    kp = np.asarray(keypoints, dtype=np.float64)
    idx = np.array([MEDIAPIPE_FRAME_POINTS[f] for f in FINGERS])  # (5, 3)
    normal = palm_normal_from_keypoints(kp)[..., None, :]
    return local_frames(kp[..., idx[:, 0], :], kp[..., idx[:, 1], :], kp[..., idx[:, 2], :], normal)
