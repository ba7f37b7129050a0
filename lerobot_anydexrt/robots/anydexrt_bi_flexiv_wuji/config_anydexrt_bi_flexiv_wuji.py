"""Settings of the two-handed `anydexrt_bi_flexiv_wuji` robot (`--robot.type=anydexrt_bi_flexiv_wuji`).

LeRobot's pair pattern (`bi_so_follower`): one `anydexrt_flexiv_wuji` configuration per side, set with
`--robot.left.<field>` / `--robot.right.<field>` (every arm and hand backend of the one-armed robot; their
`side` is their place);
`--robot.id` names both, as `<id>_left` / `<id>_right`. The defaults are two mock arms with mock Wuji hands.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.robots.config import RobotConfig

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import (
    AnyDexRTFlexivWujiConfig,
    remember_robot_config,
)


@RobotConfig.register_subclass("anydexrt_bi_flexiv_wuji")
@dataclass
class AnyDexRTBiFlexivWujiConfig(RobotConfig):
    """Two arms, each with its hand; a fault on one side stops that side's devices."""

    left: AnyDexRTFlexivWujiConfig = field(default_factory=lambda: AnyDexRTFlexivWujiConfig(side="left"))
    right: AnyDexRTFlexivWujiConfig = field(default_factory=lambda: AnyDexRTFlexivWujiConfig(side="right"))

    def __post_init__(self) -> None:
        super().__post_init__()
        for side in ("left", "right"):  # a side is its place in the pair (draccus builds a part from the
            part = getattr(self, side)  # one-armed defaults once any of its flags is given)
            if part.side != side:
                part.side = side
                part.__post_init__()
        if self.left.arm == self.right.arm == "flexiv" and self.left.robot_sn == self.right.robot_sn:
            raise AnyDexRTError(f"Both arms have serial number {self.left.robot_sn}; give each side its own robot_sn.")
        remember_robot_config(self)

    @property
    def side(self) -> str:
        return "both"

    @property
    def hand_kind(self) -> str | None:
        """The hand kind of both sides, None when they carry different hands."""
        return self.left.hand_kind if self.left.hand_kind == self.right.hand_kind else None
