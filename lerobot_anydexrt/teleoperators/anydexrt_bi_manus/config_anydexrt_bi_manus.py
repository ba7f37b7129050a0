"""Configuration of the two-handed `anydexrt_bi_manus` teleoperator (`--teleop.type=anydexrt_bi_manus`).

LeRobot's pair pattern (`bi_so_leader`): one `anydexrt_manus` configuration per hand, set with
`--teleop.left.<field>` / `--teleop.right.<field>` (their `side` is their place); `--teleop.id` names both,
as `<id>_left` / `<id>_right`.
The defaults run with no hardware: two simulated gloves (the same simulated operator, the left glove
mirrored) and trackers; the default live ports differ (9871 left, 9870 right).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from lerobot.teleoperators.config import TeleoperatorConfig

from lerobot_anydexrt import sides
from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import (
    AnyDexRTManusConfig,
    TeleopConfigError,
    check_robot_side,
)


def _part(**settings) -> AnyDexRTManusConfig:
    with sides.composing():
        return AnyDexRTManusConfig(**settings)


@TeleoperatorConfig.register_subclass("anydexrt_bi_manus")
@dataclass
class AnyDexRTBiManusConfig(TeleoperatorConfig):
    """Two gloves and two trackers, one retargeter and one safety pipeline per hand."""

    left: AnyDexRTManusConfig = field(default_factory=lambda: _part(side="left", live_port=9871))
    right: AnyDexRTManusConfig = field(default_factory=lambda: _part(side="right"))
    # Both hands use the simulated operator's retargeter when `<id>_<side>` has no calibration (as
    # `--teleop.default_retargeter` of the one-handed teleoperator).
    default_retargeter: bool = False

    def __post_init__(self) -> None:
        for side in ("left", "right"):  # a hand's side is its place in the pair (draccus builds a part from
            part = getattr(self, side)  # the one-handed defaults once any of its flags is given)
            if part.side != side:
                part.side = side
                with sides.composing():
                    part.__post_init__()
        check_robot_side("both")
        left, right = self.left, self.right
        if "live" == left.glove == right.glove and (left.live_host, left.live_port) == (
            right.live_host,
            right.live_port,
        ):
            raise TeleopConfigError(
                f"both gloves listen on {left.live_host}:{left.live_port}; give --teleop.left.live_port another port"
            )
