"""The operator's hand size from glove keypoints, so a retargeter trained on one hand serves another.

The mapper sees fingertip positions only, so another operator's hand of another size is read as poses
the training hand never made: on held-out simulated operators (hand scales 0.87 and 1.12 against the
training operator's 1.04) mapper LMC rises by several points on every hand once each operator's
fingertips are scaled about the wrist to the training hand's size (`docs/retargeter.md`, the size match
section), more than training on copies of the recording at other sizes (`TrainConfig.hand_scales`) gave.

The size is the palm length, wrist to middle-finger knuckle (MediaPipe keypoints 0 and 9): the palm is
rigid, so it reads the same in every pose, and every glove skeleton has both points.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.errors import HumanDataError

WRIST, MIDDLE_MCP = 0, 9
# Palm lengths outside this range are not a human hand in metres (wrong units or a broken skeleton).
PLAUSIBLE_PALM_M = (0.04, 0.16)


def is_plausible_palm(value: object) -> bool:
    """Whether `value` is a human palm length in metres (a finite number within PLAUSIBLE_PALM_M)."""
    try:
        value = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return False
    return PLAUSIBLE_PALM_M[0] <= value <= PLAUSIBLE_PALM_M[1]


def palm_length(keypoints: np.ndarray) -> np.ndarray:
    """Wrist to middle-knuckle distance (...,) in metres from MediaPipe keypoints (..., 21, 3)."""
    kp = np.asarray(keypoints, dtype=np.float64)
    if kp.shape[-2:] != (21, 3):
        raise HumanDataError(f"Hand size needs MediaPipe keypoints of shape (..., 21, 3), got {kp.shape}.")
    return np.linalg.norm(kp[..., MIDDLE_MCP, :] - kp[..., WRIST, :], axis=-1)


def operator_palm_length(keypoints: np.ndarray) -> float:
    """One operator's palm length in metres: the median over frames (N, 21, 3), robust to glove glitches."""
    lengths = palm_length(keypoints).reshape(-1)
    lengths = lengths[np.isfinite(lengths)]
    if lengths.size == 0:
        raise HumanDataError("No finite keypoints to measure the operator's hand size from.")
    value = float(np.median(lengths))
    if not is_plausible_palm(value):
        lo, hi = PLAUSIBLE_PALM_M
        raise HumanDataError(
            f"The palm (wrist to middle knuckle) measures {1000 * value:.0f} mm, not {1000 * lo:.0f}-{1000 * hi:.0f} "
            "mm: are the keypoints in metres and in MediaPipe order?"
        )
    return value
