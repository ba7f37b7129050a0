"""A simulated data glove: what a glove would measure of a simulated operator's true pose.

Errors are those of a calibrated commercial glove. Per session the glove draws a bias and a gain error per joint, its
own (slightly wrong) skeleton - the hand's size misjudged, segment lengths and joint bases off by a few
percent - and optionally a misaligned sensor frame. Per frame it adds joint noise and keypoint
jitter, and some frames are dropped (the previous measurement repeats, as a stale glove stream does).
Recomputing fingertips from biased angles on the wrong skeleton is what makes touching fingertips read
~1-2 cm apart (the paper's pinch gap), so the contact labels stay the true ones.

Presets: `ideal` (no error: the true keypoints), `manus` (default: a calibrated commercial glove) and
`noisy` (an uncalibrated glove under interference).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.human.data import HumanData
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.pinch import pinch_labels


@dataclass(frozen=True)
class GlovePreset:
    """Error magnitudes of one glove (standard deviations unless said)."""

    name: str
    joint_bias_deg: float  # per session and joint
    joint_gain: float  # relative gain error per session and joint
    joint_noise_deg: float  # per frame and joint
    size_error: float  # relative error of the glove's hand-size estimate
    segment_error: float  # relative error per segment length of the glove's skeleton
    base_error_m: float  # joint base positions of the glove's skeleton, per axis
    jitter_m: float  # per frame and keypoint, per axis
    drop_rate: float  # probability that a frame repeats the previous one
    misalignment_deg: float  # sensor frame rotation about a random axis, per session
    rate_hz: float  # stream rate


PRESETS: dict[str, GlovePreset] = {
    p.name: p
    for p in (
        GlovePreset("ideal", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 120.0),
        GlovePreset("manus", 3.0, 0.04, 1.0, 0.03, 0.025, 0.002, 0.0005, 0.02, 3.0, 120.0),
        GlovePreset("noisy", 10.0, 0.15, 4.0, 0.08, 0.08, 0.005, 0.002, 0.08, 8.0, 90.0),
    )
}
DEFAULT_PRESET = "manus"


def glove_preset(name: str) -> GlovePreset:
    """The named preset, or an `AnyDexRTError` listing the known ones."""
    if name not in PRESETS:
        raise AnyDexRTError(f"unknown glove preset {name!r}; use one of {', '.join(PRESETS)}.")
    return PRESETS[name]


@dataclass(frozen=True)
class GloveReading:
    """A measurement and the truth behind it: `measured` (what a retargeter gets; its `labels` and
    `true_fingertips` are the true ones), `true` (the error-free keypoints), `q_true (N, 5, 4)`,
    `dropped (N,)` (frames that repeat the previous measurement)."""

    measured: HumanData
    true: HumanData
    q_true: np.ndarray
    dropped: np.ndarray


class SimulatedGlove:
    """One glove session on one operator; `measure` may be called repeatedly to stream a recording."""

    def __init__(self, operator: SimulatedOperator, preset: str | GlovePreset = DEFAULT_PRESET, seed: int = 0):
        self.operator = operator
        self.preset = glove_preset(preset) if isinstance(preset, str) else preset
        self._rng = np.random.default_rng([seed, operator.index, operator.population_seed])
        p, rng, shape = self.preset, self._rng, operator.skeleton.lower.shape
        self.bias = np.deg2rad(rng.normal(0.0, p.joint_bias_deg, shape))
        self.gain = 1.0 + rng.normal(0.0, p.joint_gain, shape)
        size = 1.0 + rng.normal(0.0, p.size_error)
        self.skeleton = operator.skeleton.scaled(size).varied(rng, p.segment_error, p.base_error_m)
        axis = rng.normal(size=3)
        self.rotation = Rotation.from_rotvec(
            np.deg2rad(rng.normal(0.0, p.misalignment_deg)) * axis / np.linalg.norm(axis)
        )
        self._last: np.ndarray | None = None

    def keypoints(self, q_true: np.ndarray) -> np.ndarray:
        """Measured keypoints (N, 21, 3) of poses (N, 5, 4) held still (no dropped frames): for anchors."""
        p, rng = self.preset, self._rng
        q_true = np.asarray(q_true, dtype=np.float64)
        angles = self.gain * q_true + self.bias + np.deg2rad(rng.normal(0.0, p.joint_noise_deg, q_true.shape))
        keypoints = self.skeleton.forward(angles)
        keypoints[:, 1:] += rng.normal(0.0, p.jitter_m, keypoints[:, 1:].shape)
        return keypoints @ self.rotation.as_matrix().T

    def measure(self, q_true: np.ndarray, timestamps: np.ndarray | None = None, held: bool = False) -> GloveReading:
        """Measure true joint angles (N, 5, 4) (a stream continues across calls).

        `held`: independent poses each held still (labelled pinch sets), so no frame repeats another;
        a dropped frame would pair one pose's fingertips with the next pose's pinch label.
        """
        q_true = np.asarray(q_true, dtype=np.float64)
        n = len(q_true)
        keypoints = self.keypoints(q_true)
        dropped = np.zeros(n, dtype=bool) if held else self._rng.random(n) < self.preset.drop_rate
        if self._last is None:
            dropped[0] = False
        for i in np.flatnonzero(dropped):  # hold the last delivered frame
            keypoints[i] = keypoints[i - 1] if i else self._last
        self._last = keypoints[-1].copy()

        true_kp = self.operator.skeleton.forward(q_true)
        labels = pinch_labels(true_kp)
        meta = {**self.operator.describe(), "glove": self.preset.name}
        true = HumanData.from_keypoints(true_kp, labels=labels, timestamps=timestamps, meta=meta)
        measured = HumanData.from_keypoints(
            keypoints, labels=labels, timestamps=timestamps, true_fingertips=true.fingertips, meta=meta
        )
        return GloveReading(measured=measured, true=true, q_true=q_true, dropped=dropped)
