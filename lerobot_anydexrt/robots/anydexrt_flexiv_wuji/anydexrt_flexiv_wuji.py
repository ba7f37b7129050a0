"""The `anydexrt_flexiv_wuji` LeRobot robot: a Flexiv arm carrying a dexterous hand.

The robot owns the safety rules; backends only move devices (`backends.py`). Every command passes
through `send_action`, which

1. refuses an action that lacks keys (a configuration error: nothing is sent),
2. replaces NaN / inf values by the previous command (a transient fault: counted, logged once per kind),
3. clamps hand targets to the hand model's joint limits, to the joint velocity limit relative to the
   previous command (`max_hand_joint_vel`, on by default) and, if set, to `max_relative_target` around
   the measured positions,
4. clamps the TCP target to the workspace box and to the TCP velocity limits relative to the previous
   command,

and returns exactly what it sent. A `HardwareError` (or anything else) from a backend stops the arm,
disables the hand and leaves the robot disconnected before the error reaches the caller, so no further
command can go out after a fault. `disconnect()` does the same shutdown, is idempotent, and still tries
every device when one of them fails.

The raw operator data the teleoperator sends beside the command (`features.operator_keys`) are part of
`action_features`, so `lerobot-record` writes them after the command in every action; `send_action` does
not use them. The observation holds the robot's own state only, with the TCP quaternion kept in one
hemisphere (`pose.Hemisphere`).
"""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from functools import cached_property
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from lerobot.cameras import make_cameras_from_configs
from lerobot.lerobot_types import RobotAction, RobotObservation
from lerobot.robots.robot import Robot
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from lerobot_anydexrt import sides
from lerobot_anydexrt.errors import AnyDexRTError, HardwareError
from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.arm import make_arm
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import AnyDexRTFlexivWujiConfig
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand import make_hand
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.limits import (
    cap_relative,
    clamp_joints,
    hold_nonfinite,
    limit_joint_step,
    limit_tcp,
    relative_caps,
)
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import Hemisphere
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.sim_camera import SIM_CAMERA_KEY, SimCamera, render_bars
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.wakeups import PROCESS_WAKEUPS

logger = logging.getLogger(__name__)


class AnyDexRTFlexivWuji(Robot):
    """Arm (mock | flexiv) + hand (mock | wuji | can) of any supported hand kind; see the module docstring."""

    config_class = AnyDexRTFlexivWujiConfig
    name = "anydexrt_flexiv_wuji"

    def __init__(self, config: AnyDexRTFlexivWujiConfig) -> None:
        super().__init__(config)
        from lerobot_anydexrt.hands import load_hand  # torch-backed; only needed once a robot is built

        self.config = config
        self.hand_model = load_hand(config.hand_model_name)
        self._arm_keys = features.arm_action_keys()
        self._hand_keys = features.hand_action_keys(self.hand_model)
        # Key lists built once: the 100 Hz loop only zips values into them.
        self._state_keys = features.observation_keys(self.hand_model)
        self._tcp_sign = Hemisphere()
        self._lower = np.asarray(self.hand_model.lower, dtype=float)
        self._upper = np.asarray(self.hand_model.upper, dtype=float)
        self._caps = relative_caps(config.max_relative_target, self._hand_keys)
        self._workspace_min = np.asarray(config.workspace_min, dtype=float)
        self._workspace_max = np.asarray(config.workspace_max, dtype=float)
        self.arm = make_arm(config)
        self.hand = make_hand(config, self.hand_model)
        self.cameras = make_cameras_from_configs(config.cameras)
        if config.sim_camera:
            self.cameras[SIM_CAMERA_KEY] = SimCamera(
                self._render_state, config.sim_camera_height, config.sim_camera_width
            )
        if not self.cameras:
            logger.warning(
                "%s has no camera: ACT and diffusion refuse a dataset without images; record with "
                "--robot.cameras=... or --robot.sim_camera=true to train them.",
                self,
            )
        self.faults = FaultLog(logger, str(self))
        self._clock = time.monotonic
        self._connected = False
        self._holds_wakeups = False
        self._last_tcp = np.zeros(7)
        self._last_q = np.zeros(len(self._hand_keys))
        self._last_time = 0.0
        self._measured_tcp, self._measured_q = (
            np.asarray(config.mock_home_tcp, dtype=float),
            self.hand_model.neutral_q(),
        )
        sides.claim("robot", config.side, self, "--robot.side")

    # --- calibration: none needed; never parse a stray {id}.json as motor calibration ---------------

    def _load_calibration(self, fpath: Path | None = None) -> None:
        """No motor calibration exists for this robot; a file at the calibration path is not ours to parse."""

    def _save_calibration(self, fpath: Path | None = None) -> None:
        """Nothing to save (see `_load_calibration`)."""

    @property
    def is_calibrated(self) -> bool:
        return True

    def calibrate(self) -> None:
        """No-op: the arm and hand are factory calibrated and the retargeting is calibration-free."""

    def configure(self) -> None:
        """No-op: the backends configure their devices in `connect()`."""

    # --- features ---------------------------------------------------------------------------------

    @cached_property
    def observation_features(self) -> dict[str, type | tuple]:
        return {**features.observation_features(self.hand_model), **self._camera_features()}

    @cached_property
    def action_features(self) -> dict[str, type]:
        return features.action_features(self.hand_model)

    def _camera_features(self) -> dict[str, tuple]:
        shapes: dict[str, tuple] = {}
        for key, cam in self.cameras.items():
            if getattr(cam, "use_rgb", True):
                shapes[key] = (cam.height, cam.width, 3)
            if getattr(cam, "use_depth", False):
                shapes[f"{key}_depth"] = (cam.height, cam.width, 1)
        return shapes

    # --- connection -------------------------------------------------------------------------------

    @property
    def is_connected(self) -> bool:
        return self._connected and all(cam.is_connected for cam in self.cameras.values())

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        with self._shutdown_on_error():
            self.arm.connect()
            self.hand.connect()
            for cam in self.cameras.values():
                cam.connect()
            self._last_tcp = self.arm.read().tcp
            self._last_q = self.hand.read()
        self._tcp_sign.reset()
        self._last_time = self._clock()
        if self.config.prompt_wakeups and not self._holds_wakeups:
            PROCESS_WAKEUPS.acquire()
            self._holds_wakeups = True
        self._connected = True
        logger.info(
            "%s connected (arm=%s, hand=%s/%s).", self, self.config.arm, self.config.hand, self.config.hand_kind
        )

    def disconnect(self) -> None:
        """Stop the arm, disable the hand (unless `disable_torque_on_disconnect` is off), release everything.

        Safe to call at any time and more than once; every device is tried even if one fails, and the
        first failure is raised afterwards.
        """
        errors = self._shutdown(disable_joints=self.config.disable_torque_on_disconnect)
        if errors:
            more = f" ({len(errors) - 1} more in the log)" if len(errors) > 1 else ""
            raise HardwareError(f"Disconnecting {self} failed: {errors[0]}{more}") from None

    def _shutdown(self, disable_joints: bool) -> list[str]:
        """Arm first (the moving mass), then hand, then cameras; returns the error messages."""
        self._connected = False
        if self._holds_wakeups:
            PROCESS_WAKEUPS.release()
            self._holds_wakeups = False
        errors = []
        for what, close in (
            ("arm", self.arm.close),
            ("hand", lambda: self.hand.close(disable_joints=disable_joints)),
            *((f"camera {key}", cam.disconnect) for key, cam in self.cameras.items() if cam.is_connected),
        ):
            try:
                close()
            except Exception as exc:  # keep going: the other devices must still be stopped
                errors.append(f"{what}: {exc}")
                logger.error("Could not close the %s of %s: %s", what, self, exc)
        return errors

    @contextmanager
    def _shutdown_on_error(self) -> Iterator[None]:
        """Any exception from a device stops the arm and disables the hand before it propagates."""
        try:
            yield
        except BaseException as exc:
            self.faults.report(
                "hardware" if isinstance(exc, HardwareError) else f"error.{type(exc).__name__}", str(exc)
            )
            self._shutdown(disable_joints=True)
            raise

    # --- observation ------------------------------------------------------------------------------

    @check_if_not_connected
    def get_observation(self) -> RobotObservation:
        with self._shutdown_on_error():
            arm = self.arm.read()
            q = self.hand.read()
            self._measured_tcp, self._measured_q = arm.tcp, q  # what the sim camera draws
            images = {}
            for key, cam in self.cameras.items():
                if getattr(cam, "use_rgb", True):
                    images[key] = cam.read_latest()
                if getattr(cam, "use_depth", False):
                    images[f"{key}_depth"] = cam.read_latest_depth()
        tcp = self._tcp_sign.keep(arm.tcp)
        obs: dict[str, Any] = dict(zip(self._state_keys, chain(arm.q.tolist(), tcp.tolist(), q.tolist()), strict=True))
        obs.update(images)
        return obs

    def _render_state(self) -> np.ndarray:
        """The sim camera's frame of the last measured hand joints and TCP position."""
        hand_unit = (np.asarray(self._measured_q, dtype=float) - self._lower) / np.maximum(
            self._upper - self._lower, 1e-9
        )
        tcp_unit = (self._measured_tcp[:3] - self._workspace_min) / (self._workspace_max - self._workspace_min)
        return render_bars(hand_unit, tcp_unit, self.config.sim_camera_height, self.config.sim_camera_width)

    # --- action -----------------------------------------------------------------------------------

    @check_if_not_connected
    def send_action(self, action: RobotAction) -> RobotAction:
        """Validate, limit and send one action; returns the action actually sent (see the module docstring)."""
        tcp_wanted = self._values(action, self._arm_keys)
        q_wanted = self._values(action, self._hand_keys)

        tcp_wanted, tcp_bad = hold_nonfinite(tcp_wanted, self._last_tcp)
        q_wanted, q_bad = hold_nonfinite(q_wanted, self._last_q)
        if tcp_bad or q_bad:
            self.faults.report("action.nonfinite", "NaN/inf action values are replaced by the previous command")

        now = self._clock()
        dt = min(max(0.0, now - self._last_time), self.config.max_step_dt_s)
        tcp = limit_tcp(
            tcp_wanted,
            self._last_tcp,
            self._workspace_min,
            self._workspace_max,
            self.config.max_tcp_linear_vel * dt,
            self.config.max_tcp_angular_vel * dt,
        )
        with self._shutdown_on_error():
            if self._caps is not None:
                q_wanted = cap_relative(q_wanted, self.hand.read(), self._caps)
            q = clamp_joints(q_wanted, self._lower, self._upper)
            q = limit_joint_step(q, self._last_q, self.config.max_hand_joint_vel * dt)
            self.arm.send(tcp)
            self.hand.send(q)
        self._last_tcp, self._last_q, self._last_time = tcp, q, now
        sent = dict(zip(self._arm_keys, tcp.tolist(), strict=True))
        sent.update(zip(self._hand_keys, q.tolist(), strict=True))
        return sent

    def _values(self, action: Mapping[str, Any], keys: list[str]) -> np.ndarray:
        try:
            return np.array([float(action[key]) for key in keys])
        except KeyError:
            missing = [key for key in keys if key not in action]
            raise AnyDexRTError(
                f"The action lacks {len(missing)} of the robot's keys (e.g. {missing[0]!r}); send every key of "
                f"robot.action_features (hand_kind={self.config.hand_kind!r})."
            ) from None
        except (TypeError, ValueError) as exc:
            raise AnyDexRTError(f"Action values must be numbers ({exc}); send one float per action key.") from exc
