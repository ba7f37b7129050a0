"""Flexiv Rizon arm through `flexivrdk` 1.9.x in non-real-time Cartesian motion-force mode.

Start-up follows the RDK's own sequence: clear a pending fault, enable, wait until operational, zero the
force/torque sensor with the `ZeroFTSensor` primitive (SwitchMode into the Cartesian force mode faults
otherwise), then switch to `NRT_CARTESIAN_MOTION_FORCE` and stream targets with
`SendCartesianMotionForce` (the RDK's motion generator smooths the 20–100 Hz stream). Poses are
[x, y, z, qw, qx, qy, qz] in the world frame, metres. `Stop()` on close. Every SDK exception becomes a
`HardwareError`, so the robot's fault handling treats the arm like any other device.

`flexivrdk` is imported in `connect()` only: the module imports without the optional extra.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.backends import ArmState
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.sdk import require_sdk

POLL_PERIOD_S = 0.1
ZERO_FT_PRIMITIVE = "ZeroFTSensor"


@dataclass(frozen=True)
class MotionLimits:
    """The limits the RDK motion generator applies to every streamed target."""

    max_linear_vel: float
    max_angular_vel: float
    max_linear_acc: float
    max_angular_acc: float


class FlexivArm:
    """Rizon arm backend; see the module docstring."""

    def __init__(
        self,
        robot_sn: str,
        limits: MotionLimits,
        operational_timeout_s: float,
        clear_fault_timeout_s: int,
        sleep: Callable[[float], None] = time.sleep,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._robot_sn = robot_sn
        self._limits = limits
        self._operational_timeout_s = operational_timeout_s
        self._clear_fault_timeout_s = clear_fault_timeout_s
        self._sleep = sleep
        self._clock = clock
        self._robot: Any = None

    def connect(self) -> None:
        rdk = require_sdk("flexivrdk", extra="flexiv", backend="flexiv arm")
        robot = self._sdk("connect", rdk.Robot, self._robot_sn)
        self._robot = robot
        if self._sdk("read the fault state", robot.fault) and not self._sdk(
            "clear the fault", robot.ClearFault, self._clear_fault_timeout_s
        ):
            raise HardwareError(
                f"Flexiv {self._robot_sn} has a fault that cannot be cleared; clear it in Flexiv Elements "
                "(or power-cycle the robot) and connect again."
            )
        self._sdk("enable", robot.Enable)
        self._wait(
            lambda: robot.operational(),
            "become operational",
            "release the E-stop, put the robot in Auto (remote) mode and check Flexiv Elements",
        )
        self._sdk("switch to primitive execution", robot.SwitchMode, rdk.Mode.NRT_PRIMITIVE_EXECUTION)
        self._sdk("zero the force/torque sensor", robot.ExecutePrimitive, ZERO_FT_PRIMITIVE, {})
        self._wait(
            lambda: bool(robot.primitive_states().get("terminated")),
            "finish zeroing the force/torque sensor",
            "make sure nothing touches the robot or its tool, then connect again",
        )
        self._sdk("switch to Cartesian motion-force mode", robot.SwitchMode, rdk.Mode.NRT_CARTESIAN_MOTION_FORCE)

    def read(self) -> ArmState:
        robot = self._connected()
        if self._sdk("read the fault state", robot.fault):
            raise HardwareError(f"Flexiv {self._robot_sn} reports a fault; check Flexiv Elements, then reconnect.")
        states = self._sdk("read the robot states", robot.states)
        return ArmState(q=np.asarray(states.q, dtype=float), tcp=np.asarray(states.tcp_pose, dtype=float))

    def send(self, pose: np.ndarray) -> None:
        robot = self._connected()
        self._sdk(
            "send a Cartesian target",
            robot.SendCartesianMotionForce,
            [float(v) for v in pose],
            [0.0] * 6,
            max_linear_vel=self._limits.max_linear_vel,
            max_angular_vel=self._limits.max_angular_vel,
            max_linear_acc=self._limits.max_linear_acc,
            max_angular_acc=self._limits.max_angular_acc,
        )

    def close(self) -> None:
        robot, self._robot = self._robot, None
        if robot is not None:
            self._sdk("stop", robot.Stop)

    def _connected(self) -> Any:
        if self._robot is None:
            raise HardwareError("The Flexiv arm is not connected; call connect() first.")
        return self._robot

    def _wait(self, condition: Callable[[], Any], goal: str, advice: str) -> None:
        deadline = self._clock() + self._operational_timeout_s
        while not self._sdk("poll its state", condition):
            if self._clock() >= deadline:
                raise HardwareError(
                    f"Flexiv {self._robot_sn} did not {goal} within {self._operational_timeout_s:g} s; {advice}."
                )
            self._sleep(POLL_PERIOD_S)

    def _sdk(self, what: str, call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        try:
            return call(*args, **kwargs)
        except HardwareError:
            raise
        except Exception as exc:  # the RDK raises RuntimeError / logic_error / invalid_argument wrappers
            raise HardwareError(
                f"Flexiv RDK failed to {what} on {self._robot_sn} ({type(exc).__name__}: {exc}); "
                "check the network link, the serial number and the robot's state in Flexiv Elements."
            ) from exc
