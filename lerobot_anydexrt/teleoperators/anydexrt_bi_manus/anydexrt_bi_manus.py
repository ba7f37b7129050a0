"""`AnyDexRTBiManus`: two `anydexrt_manus` teleoperators, one per hand, keys prefixed `left_` / `right_`.

Composes the one-handed device (LeRobot's `bi_so_leader` pattern, `BimanualMixin` for connect /
calibrate / disconnect): each hand keeps its own glove, tracker, retargeter, calibration (`<id>_left`,
`<id>_right`, the same a one-handed `anydexrt_manus` of that id uses) and safety pipeline, so a stale or
faulty glove holds its own hand only.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cached_property
from pathlib import Path
from typing import Any

from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.utils.bimanual import BimanualMixin
from lerobot.utils.decorators import check_if_not_connected

from lerobot_anydexrt import sides
from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus

from .config_anydexrt_bi_manus import AnyDexRTBiManusConfig

SIDE_PREFIXES = ("left_", "right_")


class AnyDexRTBiManus(BimanualMixin, Teleoperator):
    """Teleoperator `anydexrt_bi_manus`; every setting is in `AnyDexRTBiManusConfig`."""

    config_class = AnyDexRTBiManusConfig
    name = "anydexrt_bi_manus"

    def __init__(self, config: AnyDexRTBiManusConfig):
        super().__init__(config)
        self.config = config
        with sides.composing():
            self.left_arm = AnyDexRTManus(self._side_config(config.left, "left"))
            self.right_arm = AnyDexRTManus(self._side_config(config.right, "right"))
        sides.claim("teleop", "both", self, f"--teleop.type={self.name}")

    def _side_config(self, side_config: Any, side: str) -> Any:
        """The hand's settings named `<id>_<side>`; its calibration lives where the one-handed teleoperator
        keeps it (unless `--teleop.calibration_dir` is given), so one calibration per side serves both."""
        return replace(
            side_config,
            id=f"{self.config.id}_{side}" if self.config.id else None,
            calibration_dir=self.config.calibration_dir,
            default_retargeter=side_config.default_retargeter or self.config.default_retargeter,
        )

    @property
    def left(self) -> AnyDexRTManus:
        return self.left_arm

    @property
    def right(self) -> AnyDexRTManus:
        return self.right_arm

    def _load_calibration(self, fpath: Path | None = None) -> None:
        """Each hand's retargeter is its own calibration (`<id>_left`, `<id>_right`); there is no pair file."""

    def _save_calibration(self, fpath: Path | None = None) -> None:
        """Nothing to write: each hand's calibration flow saves its own artifact."""

    @cached_property
    def action_features(self) -> dict[str, type]:
        return {
            f"{p}{k}": v
            for p, arm in zip(SIDE_PREFIXES, (self.left, self.right))
            for k, v in arm.action_features.items()
        }

    @property
    def feedback_features(self) -> dict[str, type]:
        return {}

    @check_if_not_connected
    def get_action(self) -> dict[str, float]:
        action = {f"left_{k}": v for k, v in self.left.get_action().items()}
        action.update({f"right_{k}": v for k, v in self.right.get_action().items()})
        return action

    def send_feedback(self, feedback: dict[str, Any]) -> None:
        """The gloves have no actuators; feedback is ignored."""

    @check_if_not_connected
    def disconnect(self) -> None:
        try:
            self.left.disconnect()
        finally:
            self.right.disconnect()
            sides.release(self)
