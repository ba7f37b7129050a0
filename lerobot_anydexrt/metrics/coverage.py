"""C-space coverage (GeoRT): how much of each robot fingertip workspace the retargeted human motion reaches.

The workspace is voxelised from fingertip positions of many uniform joint samples (at least 20k, so the
voxel set is not full of sampling holes); a voxel is covered when its centre lies within `radius` of
some retargeted human fingertip of that finger.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.metrics._checks import checked

MIN_WORKSPACE_SAMPLES = 20_000


@dataclass(frozen=True)
class CoverageResult:
    """Covered fraction of the workspace voxels, per robot finger and their mean."""

    fingers: tuple[str, ...]
    coverage: float
    per_finger: np.ndarray  # (F,) fraction in [0, 1]
    n_voxels: np.ndarray  # (F,) occupied workspace voxels per finger


def workspace_coverage(
    robot_tips: np.ndarray,
    mapped_tips: np.ndarray,
    voxel: float = 0.005,
    radius: float = 0.01,
    min_samples: int = MIN_WORKSPACE_SAMPLES,
) -> CoverageResult:
    """Coverage of the workspace `robot_tips` (M, F, 3) by retargeted human fingertips `mapped_tips` (N, F, 3).

    `robot_tips` should come from uniform joint samples (not a human-like sampler): coverage is measured
    against everything the robot can reach. `mapped_tips` are mapper outputs or FK of the solved joints
    (`respond_tips`), whichever level is being reported. `voxel` and `radius` in metres.
    """
    robot = checked("robot_tips", robot_tips, ("M", None, 3))
    n_fingers = robot.shape[1]
    mapped = checked("mapped_tips", mapped_tips, ("N", n_fingers, 3))
    if len(robot) < min_samples:
        raise AnyDexRTError(
            f"robot_tips has {len(robot)} samples; coverage needs at least {min_samples} uniform joint samples."
        )
    if not (voxel > 0 and radius > 0):
        raise AnyDexRTError(f"voxel and radius must be positive lengths in metres, got {voxel} and {radius}.")
    per_finger = np.empty(n_fingers)
    n_voxels = np.empty(n_fingers, dtype=np.int64)
    for j in range(n_fingers):
        cells = np.unique(np.floor(robot[:, j] / voxel).astype(np.int64), axis=0)
        distance, _ = cKDTree(mapped[:, j]).query((cells + 0.5) * voxel, distance_upper_bound=radius)
        per_finger[j] = np.mean(distance <= radius)
        n_voxels[j] = len(cells)
    return CoverageResult(FINGERS[:n_fingers], float(per_finger.mean()), per_finger, n_voxels)
