"""The one glove frame every backend returns, and the check that keeps malformed frames out.

A frame carries both clocks (host receive time for freshness, source time for ordering and
latency), the sender's sequence number, and either 21 MediaPipe keypoints or 5 fingertips in metres
in the operator wrist frame (`lerobot_anydexrt.frames`). Validation lives here so that the sim,
replay and live backends reject exactly the same things.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.frames import MEDIAPIPE_TIPS

# A human fingertip is never farther than this from the wrist; larger values mean wrong units.
MAX_REACH_M = 0.35


@dataclass(frozen=True)
class GloveFrame:
    """One glove sample. `points` is (21, 3) keypoints or (5, 3) fingertips, float64, metres."""

    host_time: float
    source_time: float
    seq: int
    points: np.ndarray
    wrist_pose: np.ndarray | None = None  # (7,) x, y, z, qw, qx, qy, qz in the glove's world frame
    stream: int = 0  # which sender owned the stream (live: +1 per takeover); a change needs re-engaging
    side: str | None = None  # the hand the sender says it measured (right / left); None: not stated

    @property
    def fingertips(self) -> np.ndarray:
        """(5, 3) fingertips, thumb to pinky."""
        if self.points.shape == (21, 3):
            return self.points[list(MEDIAPIPE_TIPS)]
        return self.points

    @property
    def keypoints(self) -> np.ndarray | None:
        """(21, 3) MediaPipe keypoints when the source sends them."""
        return self.points if self.points.shape == (21, 3) else None


def frame_fault(points: object, wrist_pose: object = None) -> str | None:
    """The fault kind of a frame's payload (`shape`, `nan`, `range`), or None when it is usable."""
    arr = np.asarray(points)
    if arr.shape not in ((21, 3), (5, 3)) or not np.issubdtype(arr.dtype, np.number):
        return "shape"
    if not np.all(np.isfinite(arr)):
        return "nan"
    if np.max(np.abs(arr)) > MAX_REACH_M + 0.1:
        return "range"
    if wrist_pose is not None:
        pose = np.asarray(wrist_pose)
        if pose.shape != (7,) or not np.issubdtype(pose.dtype, np.number):
            return "shape"
        if not np.all(np.isfinite(pose)):
            return "nan"
    return None
