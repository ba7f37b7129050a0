"""Free exploration: collect human fingertip samples finger by finger, with progress and coverage feedback.

The mapper learns each finger's shape correspondence from the spread of that finger's samples, and its
gain follows the extremes the operator reached, so a finger that was barely
moved gives a poor map. For each finger in turn the operator sweeps it through its whole range while the
tool counts two things and shows them live:

- samples: frames in which that fingertip moved at least `min_step_m` since the last counted one (a
  resting hand repeats itself and would otherwise fill the quota without adding anything);
- coverage: distinct `voxel_m` cubes that fingertip visited, the same idea as GeoRT's C-space coverage.

A finger is done when both reach their targets; when its time runs out below the minimum the phase is
refused with a sentence naming the finger (the interactive flow then offers to redo it).
"""

from __future__ import annotations

import numpy as np
from tqdm.auto import tqdm

from lerobot_anydexrt.calibration.capture import CaptureRejected, Clock, Sleep, Window, read_frames
from lerobot_anydexrt.calibration.settings import CaptureSettings, ExploreSettings
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.base import GloveSource


class FingerProgress:
    """Counts distinct samples and visited voxels of one fingertip as frames arrive.

    Counting runs on the low-passed fingertip so that glove noise on a still finger is not mistaken for
    exploration; the frames kept for training are the raw measured ones.
    """

    def __init__(self, finger: int, settings: ExploreSettings) -> None:
        self.finger = finger
        self.settings = settings
        self.samples = 0
        self.voxels: set[tuple[int, int, int]] = set()
        self._last: np.ndarray | None = None
        self._smooth: np.ndarray | None = None

    def add(self, tips: np.ndarray) -> np.ndarray:
        """Count frames (n, 5, 3); returns the mask of frames that were counted as new samples."""
        keep = np.zeros(len(tips), dtype=bool)
        alpha = self.settings.smooth_alpha
        for i, tip in enumerate(tips[:, self.finger]):
            self._smooth = tip if self._smooth is None else self._smooth + alpha * (tip - self._smooth)
            if self._last is None or np.linalg.norm(self._smooth - self._last) >= self.settings.min_step_m:
                keep[i] = True
                self._last = self._smooth
                self.voxels.add(tuple(np.floor(self._smooth / self.settings.voxel_m).astype(int)))
        self.samples += int(keep.sum())
        return keep

    @property
    def done(self) -> bool:
        return self.samples >= self.settings.min_samples and len(self.voxels) >= self.settings.target_voxels

    @property
    def coverage(self) -> float:
        """Fraction of the voxel target reached, capped at 1."""
        return min(1.0, len(self.voxels) / self.settings.target_voxels)


def explore_finger(
    source: GloveSource,
    finger: int,
    clock: Clock,
    sleep: Sleep,
    settings: ExploreSettings,
    capture: CaptureSettings,
    progress: bool = True,
) -> Window:
    """Frames of one finger's exploration (only those counted as new samples), refused below the minimum."""
    name = FINGERS[finger]
    counter = FingerProgress(finger, settings)
    kept_tips: list[np.ndarray] = []
    kept_kp: list[np.ndarray | None] = []
    bar = tqdm(total=settings.min_samples, desc=f"explore {name}", unit="sample", disable=not progress)
    elapsed = 0.0
    while elapsed < settings.max_seconds and not counter.done:
        frames = read_frames(source, settings.chunk_s, clock, sleep, capture)
        elapsed += settings.chunk_s
        if not frames:
            continue
        tips = np.stack([f.fingertips for f in frames]).astype(np.float64)
        keep = counter.add(tips)
        kept_tips += list(tips[keep])
        kept_kp += [f.keypoints for f, k in zip(frames, keep) if k]
        bar.n = min(counter.samples, settings.min_samples)
        bar.set_postfix(coverage=f"{counter.coverage:.0%}", voxels=len(counter.voxels), refresh=False)
        bar.refresh()
    bar.close()
    if counter.samples <= 1:
        raise CaptureRejected(
            "frozen", f"The {name} fingertip never moved while exploring it: the glove looks frozen; check it."
        )
    if counter.samples < settings.min_samples:
        raise CaptureRejected(
            "few",
            f"Only {counter.samples} distinct samples of the {name} in {settings.max_seconds:.0f} s (at least "
            f"{settings.min_samples} needed); move the {name} through its whole range, more widely.",
        )
    keypoints = np.stack(kept_kp) if all(k is not None for k in kept_kp) else None
    return Window(np.stack(kept_tips), keypoints)
