"""`AnyDexRTBiFlexivWuji`: two `anydexrt_flexiv_wuji` robots, one per side, keys prefixed `left_` / `right_`.

Composes the one-armed robot (LeRobot's `bi_so_follower` pattern, `BimanualMixin` for connect /
calibrate / disconnect), so each side keeps every backend and its own limits and fault handling: a
device fault stops that side's arm and hand; the other side's command of the same step still goes out
before the fault is raised.
"""

from __future__ import annotations

from dataclasses import replace
from functools import cached_property
from typing import Any

from lerobot.lerobot_types import RobotAction, RobotObservation
from lerobot.robots.robot import Robot
from lerobot.utils.bimanual import BimanualMixin
from lerobot.utils.decorators import check_if_not_connected

from lerobot_anydexrt import sides
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig

from .config_anydexrt_bi_flexiv_wuji import AnyDexRTBiFlexivWujiConfig


def prefixed(prefix: str, values: dict[str, Any]) -> dict[str, Any]:
    return {f"{prefix}{k}": v for k, v in values.items()}


def side_part(prefix: str, values: dict[str, Any]) -> dict[str, Any]:
    """The entries of `values` whose key starts with `prefix`, without it."""
    return {k.removeprefix(prefix): v for k, v in values.items() if k.startswith(prefix)}


class AnyDexRTBiFlexivWuji(BimanualMixin, Robot):
    """Robot `anydexrt_bi_flexiv_wuji`; every setting is in `AnyDexRTBiFlexivWujiConfig`."""

    config_class = AnyDexRTBiFlexivWujiConfig
    name = "anydexrt_bi_flexiv_wuji"

    def __init__(self, config: AnyDexRTBiFlexivWujiConfig) -> None:
        super().__init__(config)
        self.config = config
        with sides.composing():
            self.left_arm = AnyDexRTFlexivWuji(self._side_config(config.left, "left"))
            self.right_arm = AnyDexRTFlexivWuji(self._side_config(config.right, "right"))
        self.cameras = {**prefixed("left_", self.left_arm.cameras), **prefixed("right_", self.right_arm.cameras)}
        sides.claim("robot", "both", self, f"--robot.type={self.name}")

    def _side_config(self, side_config: AnyDexRTFlexivWujiConfig, side: str) -> AnyDexRTFlexivWujiConfig:
        return replace(
            side_config, id=f"{self.config.id}_{side}" if self.config.id else None, calibration_dir=self.calibration_dir
        )

    @cached_property
    def observation_features(self) -> dict[str, type | tuple]:
        return {
            **prefixed("left_", self.left_arm.observation_features),
            **prefixed("right_", self.right_arm.observation_features),
        }

    @cached_property
    def action_features(self) -> dict[str, type]:
        return {
            **prefixed("left_", self.left_arm.action_features),
            **prefixed("right_", self.right_arm.action_features),
        }

    @check_if_not_connected
    def get_observation(self) -> RobotObservation:
        return {
            **prefixed("left_", self.left_arm.get_observation()),
            **prefixed("right_", self.right_arm.get_observation()),
        }

    @check_if_not_connected
    def send_action(self, action: RobotAction) -> RobotAction:
        """Each side's part of `action` to its robot; a fault on one side is raised after the other side's send."""
        sent: dict[str, Any] = {}
        error: BaseException | None = None
        for prefix, robot in (("left_", self.left_arm), ("right_", self.right_arm)):
            try:
                sent.update(prefixed(prefix, robot.send_action(side_part(prefix, action))))
            except Exception as exc:  # the faulty side has stopped its devices; the other side still gets its step
                error = error or exc
        if error is not None:
            raise error
        return sent

    def disconnect(self) -> None:
        try:
            self.left_arm.disconnect()
        finally:
            self.right_arm.disconnect()
            sides.release(self)
