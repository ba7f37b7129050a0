"""Is a glove frame a hand at all? Bone lengths and wrist-relative reach against the calibrated hand.

A datagram can pass every wire check (magic, CRC, even a valid signature from a buggy client) and still
carry garbage: all zeros, noise of the right magnitude, a skeleton in the wrong frame. Such a frame is
rejected before retargeting (`glove.implausible`), so it never drives the hand. The bounds are generous
multiples of the operator's palm (wrist to middle knuckle, `human.hand_size`): every pose of the simulated
operators through every glove preset and a real recording's video keypoints pass (the tests), a frame that
is not a hand in the wrist frame does not.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.frames import MEDIAPIPE_TIPS
from lerobot_anydexrt.human.hand_size import MIDDLE_MCP, PLAUSIBLE_PALM_M, WRIST

# MediaPipe chains (wrist, then four points per digit) and each bone's length bounds, as fractions of the
# frame's palm: (metacarpal, proximal, middle, distal) per digit.
_CHAINS = np.array([[0, 1, 2, 3, 4], [0, 5, 6, 7, 8], [0, 9, 10, 11, 12], [0, 13, 14, 15, 16], [0, 17, 18, 19, 20]])
BONE_RANGE = (np.array([0.14, 0.12, 0.06, 0.03]), np.array([2.2, 1.4, 1.0, 0.9]))
# Fingertips from the wrist, fractions of the palm: distance, and the box of wrist-frame axes (x palmar,
# y toward the thumb, z toward the middle finger) any fingertip stays in; the wrist keypoint's distance
# from the frame origin.
REACH_RANGE = (0.15, 3.3)
TIP_BOX = (np.array([-1.3, -1.7, -1.0]), np.array([2.5, 2.1, 3.3]))
MAX_WRIST_OFFSET = 0.3
# How far a frame's palm may differ from the calibrated one (the palm is rigid; gloves jitter).
PALM_TOLERANCE = 1.3


def implausible(points: np.ndarray, palm_m: float | None) -> str | None:
    """Why `points` ((21, 3) keypoints or (5, 3) fingertips, metres, wrist frame) are not the calibrated
    hand, or None when they are. `palm_m`: the operator's palm length (None: any human palm)."""
    lo, hi = PLAUSIBLE_PALM_M if palm_m is None else (palm_m / PALM_TOLERANCE, palm_m * PALM_TOLERANCE)
    if points.shape == (21, 3):
        palm = float(np.linalg.norm(points[MIDDLE_MCP] - points[WRIST]))
        if not lo <= palm <= hi:
            return f"palm of {1000 * palm:.0f} mm, not {1000 * lo:.0f}-{1000 * hi:.0f} mm"
        if np.linalg.norm(points[WRIST]) > MAX_WRIST_OFFSET * palm:
            return "the wrist keypoint is not at the wrist frame's origin"
        chains = points[_CHAINS]
        bones = np.linalg.norm(np.diff(chains, axis=1), axis=-1) / palm  # (5, 4)
        if np.any(bones < BONE_RANGE[0]) or np.any(bones > BONE_RANGE[1]):
            return "bone lengths are not those of a hand"
        tips, scale_lo, scale_hi = points[list(MEDIAPIPE_TIPS)] - points[WRIST], palm, palm
    else:
        tips, scale_lo, scale_hi = points, lo, hi
    reach = np.linalg.norm(tips, axis=-1)
    if np.any(reach < REACH_RANGE[0] * scale_lo) or np.any(reach > REACH_RANGE[1] * scale_hi):
        return "fingertips are not within a hand's reach of the wrist"
    if np.any(tips < TIP_BOX[0] * scale_hi) or np.any(tips > TIP_BOX[1] * scale_hi):
        return "fingertips are outside the region a hand's fingertips reach in the wrist frame"
    return None
