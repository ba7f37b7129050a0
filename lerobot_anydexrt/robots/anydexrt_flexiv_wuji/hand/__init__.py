"""Hand backends (`--robot.hand=mock|wuji|can|can_sim`) and the factory that builds the configured one."""

from __future__ import annotations

from functools import partial
from typing import Any

import can
import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.backends import HandBackend
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import AnyDexRTFlexivWujiConfig
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_driver import CanHand
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_sim_backend import SimulatedCanHandBackend
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.mock import MockHand
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.wuji import WujiHand

__all__ = ["CanHand", "MockHand", "SimulatedCanHandBackend", "WujiHand", "can_node_ids", "make_hand"]


def can_node_ids(config: AnyDexRTFlexivWujiConfig, n_joints: int) -> list[int]:
    """The configured node ids, or 1..D (one node per joint, in hand-model order) when none are given."""
    return list(config.can_node_ids) or list(range(1, n_joints + 1))


def make_hand(config: AnyDexRTFlexivWujiConfig, hand: Any) -> HandBackend:
    """The hand backend named by `config.hand` for the hand model `hand`; no I/O before `connect()`."""
    if config.hand == "wuji":
        return WujiHand(hand.joint_names, config.wuji_serial, config.wuji_filter_cutoff_hz)
    if config.hand == "can":
        open_bus = partial(
            can.Bus, interface=config.can_interface, channel=config.can_channel, bitrate=config.can_bitrate
        )
        nodes = can_node_ids(config, len(hand.joint_names))
        return CanHand(open_bus, hand.joint_names, nodes, config.can_timeout_s, retries=config.can_retries)
    if config.hand == "can_sim":
        nodes = can_node_ids(config, len(hand.joint_names))
        return SimulatedCanHandBackend(
            hand.joint_names,
            nodes,
            np.asarray(hand.lower),
            np.asarray(hand.upper),
            np.asarray(hand.neutral_q()),
            config.can_timeout_s,
            config.mock_hand_time_constant_s,
        )
    return MockHand(
        np.asarray(hand.lower), np.asarray(hand.upper), np.asarray(hand.neutral_q()), config.mock_hand_time_constant_s
    )
