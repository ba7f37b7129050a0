"""Reading the glove during calibration: a short window of frames, and the checks that make it trustworthy.

Every capture (an anchor pose, a pinch, the open hand, a stretch of free exploration) reads frames from a
`GloveSource` for a fixed time on an injectable clock, so the headless simulated flow runs in virtual
time and the interactive one in real time through the same code. A window is refused, with the reason
in one sentence, when a frame holds NaN / inf or is malformed, when the glove stops delivering new
frames or repeats bit-identical values (a frozen glove: a living hand always trembles a little), or,
for a pose capture, when a fingertip moves more than `max_motion_m` from its mean (the operator was not
holding still). Motion is measured on a short moving average (`smooth_s`): a glove's per-frame noise and
a hand's tremor are frame to frame (through the `manus` glove preset a perfectly held pose
shows 6-10 mm raw peak fingertip motion in a 0.6 s window, 1.5-2.5 mm after a 0.1 s average; a finger
sweep shows over 30 mm), while a pose that is not held drifts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.calibration.settings import CaptureSettings
from lerobot_anydexrt.calibration.store import CalibrationError
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.base import GloveSource
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.frame import GloveFrame, frame_fault

Sleep = Callable[[float], None]
Clock = Callable[[], float]
# How often the window polls the source (the glove runs at ~100 Hz).
POLL_S = 0.004


class CaptureRejected(CalibrationError):
    """A capture window could not be trusted; `kind` is `invalid`, `frozen` or `moving`."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Window:
    """The frames of one capture: fingertips (n, 5, 3) and keypoints (n, 21, 3) when the glove sends them."""

    fingertips: np.ndarray
    keypoints: np.ndarray | None

    def motion_m(self, smooth_frames: int = 1) -> float:
        """Largest distance of any fingertip from its mean over the window, after a moving average over
        `smooth_frames` frames (1: the raw frames)."""
        tips = self.fingertips
        k = min(smooth_frames, len(tips))
        sums = np.cumsum(np.concatenate([np.zeros((1, *tips.shape[1:])), tips]), axis=0)
        smooth = (sums[k:] - sums[:-k]) / k
        return float(np.linalg.norm(smooth - smooth.mean(0), axis=-1).max())

    def mean_tips(self) -> np.ndarray:
        return self.fingertips.mean(0)


def read_frames(
    source: GloveSource, duration_s: float, clock: Clock, sleep: Sleep, settings: CaptureSettings
) -> list[GloveFrame]:
    """Every new frame of `source` for `duration_s`; refuses malformed, NaN and stalled streams."""
    frames: list[GloveFrame] = []
    start = last_new = clock()
    last_seq: int | None = None
    while (now := clock()) - start < duration_s:
        frame = source.latest()
        if frame is not None and frame.seq != last_seq:
            fault = frame_fault(frame.points, frame.wrist_pose)
            if fault is not None:
                what = "NaN or infinite values" if fault == "nan" else f"a malformed frame ({fault})"
                raise CaptureRejected(
                    "invalid", f"The glove sent {what}; check the glove connection and capture again."
                )
            frames.append(frame)
            last_seq, last_new = frame.seq, now
        elif now - last_new > settings.max_gap_s:
            raise CaptureRejected(
                "frozen",
                f"The glove delivered no new frame for {now - last_new:.2f} s (frozen or disconnected); check it and "
                "capture again.",
            )
        sleep(POLL_S)
    return frames


def read_window(
    source: GloveSource, duration_s: float, clock: Clock, sleep: Sleep, settings: CaptureSettings
) -> Window:
    """A checked window of frames (not yet checked for stillness)."""
    frames = read_frames(source, duration_s, clock, sleep, settings)
    if len(frames) < settings.min_frames:
        raise CaptureRejected(
            "frozen",
            f"The glove delivered only {len(frames)} frames in {duration_s:.1f} s (at least {settings.min_frames} "
            "needed); check it.",
        )
    tips = np.stack([f.fingertips for f in frames]).astype(np.float64)
    if np.all(tips == tips[0]):
        raise CaptureRejected(
            "frozen", "The glove repeats exactly the same values (frozen); restart the glove and capture again."
        )
    keypoints = [f.keypoints for f in frames]
    kp = np.stack(keypoints).astype(np.float64) if all(k is not None for k in keypoints) else None
    return Window(tips, kp)


def capture_still(source: GloveSource, clock: Clock, sleep: Sleep, settings: CaptureSettings) -> Window:
    """A pose capture: one window in which the hand held still."""
    window = read_window(source, settings.window_s, clock, sleep, settings)
    motion = window.motion_m(settings.smooth_frames(len(window.fingertips)))
    if motion > settings.max_motion_m:
        raise CaptureRejected(
            "moving",
            f"A fingertip moved {motion * 1000:.0f} mm during the capture (at most "
            f"{settings.max_motion_m * 1000:.0f} mm); hold the pose still and capture again.",
        )
    return window
