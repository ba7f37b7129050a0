"""Wuji hand through `wujihandpy`'s realtime controller (USB).

The SDK addresses joints as a (5, 4) array, finger-major (F1 thumb … F5 little) × J1..J4, which is the
URDF naming `right_finger{f}_joint{j}`; the mapping is built from the hand model's joint names, never
assumed from positions. Targets go through the SDK's low-pass filter (`set_joint_target_position`
never blocks), actual positions come from the controller's upstream stream. The joints are enabled
only after the first target equals the measured pose, and are disabled in `close()` whatever happened
before (the SDK examples' `finally` rule; the robot calls `close()` after a failed `connect()` too).
SDK exceptions become `HardwareError`.

`wujihandpy` is imported in `connect()` only: the module imports without the optional extra.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError, HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.sdk import require_sdk

FINGERS, JOINTS_PER_FINGER = 5, 4
_JOINT_NAME = re.compile(r"finger([1-5])_joint([1-4])$")


def wuji_joint_index(joint_names: Sequence[str]) -> np.ndarray:
    """Flat index into the SDK's (5, 4) array for each joint name (`..finger{f}_joint{j}`)."""
    index = []
    for name in joint_names:
        match = _JOINT_NAME.search(name)
        if match is None:
            raise AnyDexRTError(f"Joint {name!r} is not a Wuji joint; the wuji backend needs --robot.hand_kind=wuji.")
        finger, joint = int(match[1]), int(match[2])
        index.append((finger - 1) * JOINTS_PER_FINGER + joint - 1)
    if sorted(index) != list(range(FINGERS * JOINTS_PER_FINGER)):
        raise AnyDexRTError("The hand model does not list all 20 Wuji joints once each; use --robot.hand_kind=wuji.")
    return np.array(index)


class WujiHand:
    """Wuji hand backend; see the module docstring."""

    def __init__(self, joint_names: Sequence[str], serial: str | None, cutoff_hz: float) -> None:
        self._index = wuji_joint_index(joint_names)
        self._serial = serial
        self._cutoff_hz = cutoff_hz
        self._hand: Any = None
        self._controller: Any = None

    def connect(self) -> None:
        wuji = require_sdk("wujihandpy", extra="wuji", backend="wuji hand")
        self._hand = self._sdk("open the hand", wuji.Hand, serial_number=self._serial)
        codes = np.asarray(self._sdk("read the joint error codes", self._hand.read_joint_error_code))
        if codes.any():
            raise HardwareError(
                f"Wuji hand joints report error codes {codes.reshape(-1).tolist()}; "
                "reset them (write_joint_reset_error) or power-cycle the hand, then connect again."
            )
        present = np.asarray(self._sdk("read the joint positions", self._hand.read_joint_actual_position))
        controller = self._sdk(
            "start the realtime controller",
            self._hand.realtime_controller,
            enable_upstream=True,
            filter=wuji.filter.LowPass(cutoff_freq=self._cutoff_hz),
        )
        self._controller = self._sdk("start the realtime controller", controller.__enter__)
        self._sdk("hold the present pose", self._controller.set_joint_target_position, present)
        self._sdk("enable the joints", self._hand.write_joint_enabled, True)

    def read(self) -> np.ndarray:
        full = np.asarray(self._sdk("read the joint positions", self._active().get_joint_actual_position))
        return full.reshape(-1)[self._index].astype(float)

    def send(self, q: np.ndarray) -> None:
        full = np.empty(FINGERS * JOINTS_PER_FINGER)
        full[self._index] = q
        self._sdk(
            "set the joint targets",
            self._active().set_joint_target_position,
            full.reshape(FINGERS, JOINTS_PER_FINGER),
        )

    def close(self, disable_joints: bool = True) -> None:
        """Stop the controller and (by default) disable the joints; the disable runs even if stopping fails."""
        controller, self._controller = self._controller, None
        hand, self._hand = self._hand, None
        try:
            if controller is not None:
                self._sdk("stop the realtime controller", controller.__exit__, None, None, None)
        finally:
            if hand is not None and disable_joints:
                self._sdk("disable the joints", hand.write_joint_enabled, False)

    def _active(self) -> Any:
        if self._controller is None:
            raise HardwareError("The Wuji hand is not connected; call connect() first.")
        return self._controller

    def _sdk(self, what: str, call: Callable[..., Any], *args: Any, **kwargs: Any) -> Any:
        try:
            return call(*args, **kwargs)
        except HardwareError:
            raise
        except Exception as exc:  # the SDK raises ConnectionError / RuntimeError / TimeoutError
            raise HardwareError(
                f"wujihandpy failed to {what} ({type(exc).__name__}: {exc}); check the USB cable, the "
                "serial number (--robot.wuji_serial) and the udev permission for 0483:2000."
            ) from exc
