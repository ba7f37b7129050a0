"""Arm backends (`--robot.arm=mock|flexiv`) and the factory that builds the configured one."""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.arm.flexiv import FlexivArm, MotionLimits
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.arm.mock import MockArm
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.backends import ArmBackend
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import AnyDexRTFlexivWujiConfig

__all__ = ["FlexivArm", "MockArm", "MotionLimits", "make_arm"]


def make_arm(config: AnyDexRTFlexivWujiConfig) -> ArmBackend:
    """The arm backend named by `config.arm`; no I/O happens before its `connect()`."""
    if config.arm == "flexiv":
        limits = MotionLimits(
            max_linear_vel=config.max_tcp_linear_vel,
            max_angular_vel=config.max_tcp_angular_vel,
            max_linear_acc=config.max_tcp_linear_acc,
            max_angular_acc=config.max_tcp_angular_acc,
        )
        return FlexivArm(config.robot_sn, limits, config.operational_timeout_s, config.clear_fault_timeout_s)
    return MockArm(np.asarray(config.mock_home_tcp), config.max_tcp_linear_vel, config.max_tcp_angular_vel)
