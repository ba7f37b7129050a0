"""Kinematic stand-in for the Flexiv arm: the TCP follows its target at bounded linear / angular speed.

Like the real arm's non-real-time motion generator, the mock never jumps: between calls the TCP moves
toward the latest target by at most `max_linear_vel · dt` and `max_angular_vel · dt` (simulated time is
the wall clock, or an injected clock in tests). Joint positions come from a fixed linear model around a
Rizon-like home posture: they are plausible, smooth and repeatable, not an inverse-kinematics solution,
which is all a recorded dataset or a policy test needs from a simulated arm.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.backends import ArmState
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import normalized, rotation_delta, step_toward

# Home posture (rad) and d q / d [position (m), rotation vector (rad)] of the linear joint model.
HOME_Q = np.deg2rad([0.0, -40.0, 0.0, 90.0, 0.0, 40.0, 0.0])
JOINT_MODEL = np.array(
    [
        [0.0, 1.8, 0.0, 0.0, 0.0, 0.3],
        [1.5, 0.0, -0.8, 0.0, 0.2, 0.0],
        [0.0, 0.5, 0.0, 0.2, 0.0, 0.2],
        [-1.2, 0.0, -1.6, 0.0, 0.3, 0.0],
        [0.0, 0.4, 0.0, 0.6, 0.0, 0.4],
        [0.3, 0.0, 0.8, 0.0, 1.0, 0.0],
        [0.0, -1.8, 0.0, 0.3, 0.0, 1.0],
    ]
)


class MockArm:
    """Simulated arm; see the module docstring."""

    def __init__(
        self,
        home_tcp: np.ndarray,
        max_linear_vel: float,
        max_angular_vel: float,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        home = normalized(np.asarray(home_tcp, dtype=float))
        if home is None:
            raise HardwareError("mock_home_tcp has a zero quaternion; give a unit quaternion [qw, qx, qy, qz].")
        self._home = home
        self._max_linear_vel = max_linear_vel
        self._max_angular_vel = max_angular_vel
        self._clock = clock
        self._tcp = home.copy()
        self._target = home.copy()
        self._time = 0.0
        self._connected = False

    def connect(self) -> None:
        self._tcp = self._home.copy()
        self._target = self._home.copy()
        self._time = self._clock()
        self._connected = True

    def read(self) -> ArmState:
        self._advance()
        delta = np.concatenate([self._tcp[:3] - self._home[:3], rotation_delta(self._home, self._tcp)])
        return ArmState(q=HOME_Q + JOINT_MODEL @ delta, tcp=self._tcp.copy())

    def send(self, pose: np.ndarray) -> None:
        self._advance()
        self._target = np.asarray(pose, dtype=float).copy()

    def close(self) -> None:
        """Stop where the TCP is now (the real arm's `Stop()` also halts at the current pose)."""
        if self._connected:
            self._advance()
            self._target = self._tcp.copy()
        self._connected = False

    def _advance(self) -> None:
        if not self._connected:
            raise HardwareError("The mock arm is not connected; call connect() first.")
        now = self._clock()
        dt = max(0.0, now - self._time)
        self._time = now
        self._tcp = step_toward(self._tcp, self._target, self._max_linear_vel * dt, self._max_angular_vel * dt)
