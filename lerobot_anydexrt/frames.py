"""The shared wrist-frame convention and the one geometric rule for fingertip local frames.

Human and robot hands are expressed in the same axes (metres):
x = palm normal toward the palm side, y toward the thumb, z from the wrist toward the middle finger.
Fingers are ordered thumb, index, middle, ring, pinky; a 4-finger robot hand takes the first four.

A fingertip's local frame is built from geometry only, identically for human keypoints and robot
forward kinematics, so that its axes mean the same on both sides (raw URDF tip frames are arbitrary):

- e1: distal direction, last joint -> tip;
- e3: the bending side, from the digit's plane of flexion over its last three segments (base joint ->
  previous joint -> last joint -> tip; finger: MCP, PIP, DIP, tip; thumb: CMC, MP, IP, tip): the plane
  normal n = s0 x s1 + s1 x s2 of consecutive segments is the flexion axis with the sign of the net
  flexion, and e3 = unit(n x e1) points where the digit curls. The sign is intrinsic to the digit, never
  read off the palm normal: a palm-normal side test flips e3 by 180 degrees wherever a digit curls past
  90 degrees and across half of the thumb's poses (the thumb bends toward the fingers, ~105 degrees
  from the palm normal). Only when the last joints are nearly straight (net bend below PLANE_BLEND_RAD)
  does e3 blend into the palm normal's orthogonal part, so the frame rotates with the hand instead of
  falling back to a fixed sensor axis;
- e2 = e3 x e1.

Both sides (human keypoints, robot FK) pass the same four points, so the rule is identical on both.

Frames are returned as rotation matrices whose *columns* are (e1, e2, e3) in the hand frame, so a
vector v in the hand frame has local coordinates R^T v.
"""

from __future__ import annotations

import numpy as np
import torch

FINGERS: tuple[str, ...] = ("thumb", "index", "middle", "ring", "pinky")

# Bumped whenever the frame rule below changes: cached robot tables keyed on it are rebuilt, so old
# robot frames are never mixed with new human frames.
FRAME_RULE_VERSION = 3

# Below this mean bend of the last two joints, e3 blends towards the palm normal: glove jitter swings the
# bend direction of a nearly straight digit, and the palm normal (wrist and knuckles) is far steadier.
PLANE_BLEND_RAD = np.deg2rad(30.0)
_EPS = 1e-9


def _orthogonal_part(v: torch.Tensor, unit: torch.Tensor) -> torch.Tensor:
    return v - (v * unit).sum(-1, keepdim=True) * unit


def _unit(v: torch.Tensor) -> torch.Tensor:
    return v / torch.linalg.norm(v, dim=-1, keepdim=True).clamp_min(_EPS)


def local_frames_torch(
    tip: torch.Tensor,
    last_joint: torch.Tensor,
    prev_joint: torch.Tensor,
    base_joint: torch.Tensor,
    palm_normal: torch.Tensor,
) -> torch.Tensor:
    """Local frames (..., 3, 3) from the digit's tip, last, previous and base joint positions and the palm
    normal (..., 3): e3 from the flexion plane of the last three segments (module doc).

    Differentiable and batched over any leading dimensions (the inputs broadcast).
    """
    s0, s1, s2 = prev_joint - base_joint, last_joint - prev_joint, tip - last_joint
    e1 = _unit(s2)
    n = torch.linalg.cross(s0, s1) + torch.linalg.cross(s1, s2)
    bend = torch.linalg.cross(n, e1.expand_as(n))
    norm = lambda v: torch.linalg.norm(v, dim=-1, keepdim=True)  # noqa: E731
    scale = (norm(s0) * norm(s1) + norm(s1) * norm(s2)).clamp_min(_EPS)
    # |bend| / scale is about the mean sine of the two bends; full weight above PLANE_BLEND_RAD.
    weight = (norm(bend) / scale / np.sin(PLANE_BLEND_RAD)).clamp(0.0, 1.0)
    palm = _unit(_orthogonal_part(palm_normal.expand_as(e1), e1))
    e3 = _unit(weight * _unit(bend) + (1.0 - weight) * palm)
    e3 = _unit(_orthogonal_part(e3, e1))
    e2 = torch.linalg.cross(e3, e1)
    return torch.stack([e1, e2, e3], dim=-1)


def local_frames(tip, last_joint, prev_joint, base_joint, palm_normal):
    """Same as `local_frames_torch`, accepting numpy arrays (returns numpy) or tensors (returns tensors)."""
    if isinstance(tip, torch.Tensor):
        return local_frames_torch(tip, last_joint, prev_joint, base_joint, palm_normal)
    as_t = lambda a: torch.as_tensor(np.asarray(a, dtype=np.float64))  # noqa: E731
    return local_frames_torch(
        as_t(tip), as_t(last_joint), as_t(prev_joint), as_t(base_joint), as_t(palm_normal)
    ).numpy()


def palm_normal_from_keypoints(keypoints: np.ndarray) -> np.ndarray:
    """Palm normal (..., 3) from MediaPipe keypoints (..., 21, 3): unit(cross(index MCP - wrist, pinky MCP - wrist))."""
    kp = np.asarray(keypoints, dtype=np.float64)
    n = np.cross(kp[..., 5, :] - kp[..., 0, :], kp[..., 17, :] - kp[..., 0, :])
    return n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), _EPS)


# MediaPipe indices per finger: (tip, last joint, previous joint, base joint).
MEDIAPIPE_FRAME_POINTS: dict[str, tuple[int, int, int, int]] = {
    "thumb": (4, 3, 2, 1),
    "index": (8, 7, 6, 5),
    "middle": (12, 11, 10, 9),
    "ring": (16, 15, 14, 13),
    "pinky": (20, 19, 18, 17),
}
MEDIAPIPE_TIPS: tuple[int, ...] = (4, 8, 12, 16, 20)


def frames_from_keypoints(keypoints: np.ndarray) -> np.ndarray:
    """Human fingertip local frames (..., 5, 3, 3) from MediaPipe keypoints (..., 21, 3)."""
    kp = np.asarray(keypoints, dtype=np.float64)
    idx = np.array([MEDIAPIPE_FRAME_POINTS[f] for f in FINGERS])  # (5, 4)
    normal = palm_normal_from_keypoints(kp)[..., None, :]
    points = [kp[..., idx[:, j], :] for j in range(4)]
    return local_frames(*points, normal)
