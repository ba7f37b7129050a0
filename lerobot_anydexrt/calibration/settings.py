"""The calibration's settings, as one flat dataclass so that each is a `--teleop.calibration.<name>=` flag.

LeRobot parses the teleoperator config with draccus, which handles nested dataclasses of plain fields
well; keeping every knob here (not spread over the capture, exploration and training classes) makes
`lerobot-calibrate --help` list them in one block. The defaults are the paper's (K0 = 5 anchors per
type, lambda = 2; P2 interpolates to K = 50 / 100, `human.anchors`) and what a five-minute session needs; tests shrink
the sizes. The teleoperator config imports this module, so it imports nothing heavy at module level.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import TYPE_CHECKING, Any

from lerobot_anydexrt.calibration.store import CalibrationError

if TYPE_CHECKING:
    from lerobot_anydexrt.retarget.training import TrainConfig


@dataclass(frozen=True)
class CaptureSettings:
    """How long a capture lasts and what it tolerates."""

    window_s: float = 0.6
    # A pose capture is "still" when no fingertip, averaged over `smooth_s`, leaves its mean by more than
    # this (metres).
    max_motion_m: float = 0.006
    smooth_s: float = 0.1
    # Fewer distinct frames than this in a window means the glove is not streaming properly.
    min_frames: int = 8
    # No new frame for this long inside a window: the glove stopped (frozen or unplugged).
    max_gap_s: float = 0.25

    def __post_init__(self) -> None:
        if not (
            self.window_s > 0
            and self.max_motion_m > 0
            and self.min_frames >= 2
            and self.max_gap_s > 0
            and 0 < self.smooth_s < self.window_s
        ):
            raise CalibrationError(
                "Capture settings need a positive window, motion tolerance and gap, a smoothing time shorter than "
                "the window, and at least 2 frames."
            )

    def smooth_frames(self, n_frames: int) -> int:
        """How many of the `n_frames` frames of a window the motion check averages over."""
        return max(1, round(n_frames * self.smooth_s / self.window_s))


@dataclass(frozen=True)
class ExploreSettings:
    """Targets of the free-exploration phase, per finger."""

    min_samples: int = 300
    target_voxels: int = 60
    max_seconds: float = 40.0
    # A frame is a new sample when the fingertip, low-passed per frame with `smooth_alpha`, moved at least
    # `min_step_m` since the last sample, so glove noise on a held-still finger adds no samples.
    min_step_m: float = 0.002
    smooth_alpha: float = 0.2
    voxel_m: float = 0.005
    # Chunk of glove time read between two progress updates.
    chunk_s: float = 0.25

    def __post_init__(self) -> None:
        if (
            self.min_samples < 10
            or self.target_voxels < 1
            or self.max_seconds <= 0
            or self.voxel_m <= 0
            or not 0 < self.smooth_alpha <= 1
        ):
            raise CalibrationError(
                "Exploration needs at least 10 samples and 1 voxel per finger, a positive time limit and a smoothing "
                "factor in (0, 1]."
            )


@dataclass
class CalibrationSettings:
    """Every setting of the guided calibration (`--teleop.calibration.<field>=...`)."""

    # Anchors (appendix D): K0 captured poses per finger and type; bending with beta1 = beta2 = lambda beta3.
    anchor_count: int = 5
    anchor_lambda: float = 2.0
    # Contact classifier data: captures per pinch pair, near miss and open hand; the last repeat is held
    # out for the report's ROC. With the simulated operator, 3 repeats gave held-out AUCs of 0-1 (too few
    # distinct poses to learn from), 6 gave 0.8-1.0.
    contact_repeats: int = 6
    # Capture window and stillness.
    capture_window_s: float = 0.6
    still_tolerance_mm: float = 6.0
    # Free exploration, per finger.
    explore_min_samples: int = 300
    explore_target_voxels: int = 60
    explore_max_s: float = 40.0
    # Share of each finger's exploration (its last part) held out for the report's LMC / GMC.
    holdout_fraction: float = 0.2
    # Training (see `retarget.training.TrainConfig`): epochs of resampled points, and robot samples.
    train_epochs: int = 20
    train_points_per_epoch: int = 20_480
    robot_table_size: int = 100_000
    seed: int = 0
    report: bool = True
    progress: bool = True

    def __post_init__(self) -> None:
        if self.anchor_count < 2:
            raise CalibrationError(
                f"--teleop.calibration.anchor_count must be at least 2 poses per anchor type, got {self.anchor_count}."
            )
        if not self.anchor_lambda >= 1.0:
            raise CalibrationError(
                "--teleop.calibration.anchor_lambda must be >= 1 (the paper uses 2, Rijpkema 1.5), got "
                f"{self.anchor_lambda}."
            )
        if self.contact_repeats < 2:
            raise CalibrationError(
                "--teleop.calibration.contact_repeats must be at least 2 (one capture of each is held out)."
            )
        if not 0.0 < self.holdout_fraction < 0.5:
            raise CalibrationError(
                f"--teleop.calibration.holdout_fraction must be in (0, 0.5), got {self.holdout_fraction}."
            )
        self.capture()
        self.explore()

    @classmethod
    def from_meta(cls, meta: dict[str, Any]) -> CalibrationSettings:
        """The settings a stored calibration was made with (`calibration.json`); unknown keys are ignored."""
        known = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in meta.get("settings", {}).items() if k in known})

    def capture(self) -> CaptureSettings:
        return CaptureSettings(window_s=self.capture_window_s, max_motion_m=self.still_tolerance_mm / 1000.0)

    def explore(self) -> ExploreSettings:
        return ExploreSettings(
            min_samples=self.explore_min_samples,
            target_voxels=self.explore_target_voxels,
            max_seconds=self.explore_max_s,
        )

    def train_config(self) -> TrainConfig:
        """The training settings (`retarget.training.TrainConfig`)."""
        # Imported here for start-up time: the teleoperator's config imports this module, the trainer need not.
        from lerobot_anydexrt.retarget.training import TrainConfig

        return TrainConfig(
            epochs=self.train_epochs,
            points_per_epoch=self.train_points_per_epoch,
            robot_table_size=self.robot_table_size,
            seed=self.seed,
            progress=self.progress,
        )
