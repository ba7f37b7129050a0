"""Pinch reproduction: when the operator pinches, do the robot's thumb and finger meet?

Pinch frames are selected by the *true* human fingertips (a simulator's ground truth, or a labelled
recording), not by the glove measurement the retargeter sees: gloves fail exactly at pinches (the paper's
sensor-failure figure), and selecting by the measurement would hide that.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.pinch import CONTACT_DISTANCE_M
from lerobot_anydexrt.metrics._checks import checked

HUMAN_PINCH_M = CONTACT_DISTANCE_M  # one definition of a pinch frame for labels and scores
ROBOT_SUCCESS_M = 0.01


@dataclass(frozen=True)
class PinchResult:
    """Per thumb-finger pair (thumb-index, thumb-middle, ...) and over all pinch events.

    Rates and medians are NaN for a pair with no human pinch frame (its count is then 0).
    """

    pairs: tuple[str, ...]
    n_pinch: np.ndarray  # (F-1,) frames where the human pinches with this pair
    success_rate: np.ndarray  # (F-1,) fraction of those with robot distance below the threshold
    median_distance: np.ndarray  # (F-1,) metres, robot thumb-finger distance on those frames
    n_total: int
    overall_success_rate: float
    overall_median_distance: float


def pinch_metrics(
    true_human_tips: np.ndarray,
    robot_tips: np.ndarray,
    pinch_distance: float = HUMAN_PINCH_M,
    success_distance: float = ROBOT_SUCCESS_M,
) -> PinchResult:
    """Robot thumb-finger distances on frames where the true human thumb-finger distance < `pinch_distance`.

    true_human_tips (N, 5, 3); robot_tips (N, F, 3) for the same frames (e.g. `respond_tips` of the
    glove-measured tips); success is a robot distance below `success_distance` (metres).
    """
    human = checked("true_human_tips", true_human_tips, ("N", 5, 3))
    robot = checked("robot_tips", robot_tips, (len(human), None, 3))
    n_fingers = robot.shape[1]
    if not 2 <= n_fingers <= len(FINGERS):
        raise AnyDexRTError(f"robot_tips has {n_fingers} fingers; pinch needs a thumb and 1 to 4 other fingers.")
    human_gap = np.linalg.norm(human[:, 1:n_fingers] - human[:, :1], axis=-1)
    robot_gap = np.linalg.norm(robot[:, 1:] - robot[:, :1], axis=-1)
    pinching = human_gap < pinch_distance
    gaps = [robot_gap[pinching[:, j], j] for j in range(n_fingers - 1)]
    every = robot_gap[pinching]
    return PinchResult(
        pairs=tuple(f"thumb-{finger}" for finger in FINGERS[1:n_fingers]),
        n_pinch=pinching.sum(axis=0),
        success_rate=np.array([_success(g, success_distance) for g in gaps]),
        median_distance=np.array([_median(g) for g in gaps]),
        n_total=int(every.size),
        overall_success_rate=_success(every, success_distance),
        overall_median_distance=_median(every),
    )


def _success(gaps: np.ndarray, threshold: float) -> float:
    return float(np.mean(gaps < threshold)) if gaps.size else float("nan")


def _median(gaps: np.ndarray) -> float:
    return float(np.median(gaps)) if gaps.size else float("nan")
