"""Wrist trackers (`sim`, `openvr`, `none`) and the mounting transform from tracker to wrist.

A tracker reports its own pose in its tracking world; the arm needs the operator's wrist. The
mounting transform (tracker -> wrist, measured once for the strap) and the world -> robot-base
rotation are fixed settings; relative ("clutch") motion is applied later by the safety pipeline.
"""

from __future__ import annotations

import abc
import logging
import math
import time
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import join, quat, quat_apply, quat_from_rotvec, quat_mul

from . import poses
from .glove.base import Clock

if TYPE_CHECKING:
    from .config_anydexrt_manus import AnyDexRTManusConfig

logger = logging.getLogger("lerobot_anydexrt.teleop")


@dataclass(frozen=True)
class TrackerSample:
    """One tracker pose (w-first 7-vector, metres, tracking world frame) and when it was measured."""

    host_time: float
    pose: np.ndarray


class TrackerSource(abc.ABC):
    """A tracker backend, polled like a glove source."""

    def __init__(self, clock: Clock = time.monotonic) -> None:
        self.clock = clock

    def start(self) -> None:  # noqa: B027 - an optional hook: a backend with nothing to open keeps it
        """Open the tracking system; raise `HardwareError` when unavailable."""

    def stop(self) -> None:  # noqa: B027 - an optional hook: a backend with nothing to release keeps it
        """Release the tracking system; safe to call twice."""

    @abc.abstractmethod
    def latest(self) -> TrackerSample | None:
        """The newest valid pose, or None before the first."""

    def age(self) -> float:
        sample = self.latest()
        return math.inf if sample is None else self.clock() - sample.host_time


class NoTracker(TrackerSource):
    """No wrist tracking: an always-fresh identity pose, so the arm holds its engage pose."""

    def latest(self) -> TrackerSample:
        return TrackerSample(self.clock(), poses.IDENTITY_POSE.copy())


class SimTracker(TrackerSource):
    """A wrist drifting smoothly (a few cm, a few degrees) around a start pose, sampled at `rate` Hz."""

    def __init__(self, rate: float = 90.0, seed: int = 0, clock: Clock = time.monotonic) -> None:
        super().__init__(clock)
        rng = np.random.default_rng(seed)
        self.rate = rate
        self._freqs = rng.uniform(0.05, 0.25, size=6)
        self._phases = rng.uniform(0, 2 * np.pi, size=6)
        self._amps = np.array([0.04, 0.04, 0.03, *np.deg2rad([8.0, 8.0, 8.0])])
        self._centre = np.array([0.0, 1.0, 0.3])  # SteamVR standing universe: +y up, metres
        self._t0: float | None = None
        self._last: TrackerSample | None = None

    def start(self) -> None:
        self._t0 = self.clock()
        self._last = None

    def pose_at(self, t: float) -> np.ndarray:
        w = self._amps * np.sin(2 * np.pi * self._freqs * t + self._phases)
        return join(self._centre + w[:3], quat_from_rotvec(w[3:].tolist()))

    def latest(self) -> TrackerSample | None:
        if self._t0 is None:
            return None
        tick = math.floor((self.clock() - self._t0) * self.rate) / self.rate
        if self._last is None or self._last.host_time != self._t0 + tick:  # a loop polls twice per tick
            self._last = TrackerSample(self._t0 + tick, self.pose_at(tick))
        return self._last


class OpenVRTracker(TrackerSource):
    """A Vive generic tracker through SteamVR (`openvr`), found by serial number (first one when empty)."""

    def __init__(self, serial: str = "", faults: FaultLog | None = None, clock: Clock = time.monotonic) -> None:
        super().__init__(clock)
        self.serial = serial
        self.faults = faults or FaultLog(logger, "openvr tracker")
        self._vr = None
        self._system = None
        self._index: int | None = None
        self._last: TrackerSample | None = None

    def start(self) -> None:
        try:
            import openvr
        except ImportError as exc:
            raise HardwareError(
                "The openvr tracker needs pyopenvr: pip install 'lerobot_teleoperator_anydexrt[vive]'."
            ) from exc
        try:
            self._system = openvr.init(openvr.VRApplication_Other)
        except openvr.OpenVRError as exc:
            raise HardwareError(
                f"SteamVR is not available ({exc}); install and start SteamVR (requireHmd=false for tracker-only use)."
            ) from exc
        self._vr = openvr
        self._index = self._find_index()

    def _find_index(self) -> int:
        vr, system = self._vr, self._system
        found = []
        for i in range(vr.k_unMaxTrackedDeviceCount):
            if system.getTrackedDeviceClass(i) == vr.TrackedDeviceClass_GenericTracker:
                serial = system.getStringTrackedDeviceProperty(i, vr.Prop_SerialNumber_String)
                if not self.serial or serial == self.serial:
                    return i
                found.append(serial)
        self.stop()
        listed = ", ".join(found) if found else "none"
        raise HardwareError(
            f"No Vive tracker with serial {self.serial or '(any)'} is connected (found: {listed}); set "
            "--teleop.tracker_serial."
        )

    def stop(self) -> None:
        if self._vr is not None:
            self._vr.shutdown()
            self._vr = self._system = None

    def latest(self) -> TrackerSample | None:
        if self._system is None or self._index is None:
            return self._last
        vr = self._vr
        device_poses = self._system.getDeviceToAbsoluteTrackingPose(
            vr.TrackingUniverseStanding, 0, vr.k_unMaxTrackedDeviceCount
        )
        pose = device_poses[self._index]
        if not (pose.bPoseIsValid and pose.eTrackingResult == vr.TrackingResult_Running_OK):
            self.faults.report("tracker.lost", f"tracker {self.serial or self._index} has no valid pose")
            return self._last  # ages: the safety watchdog holds, then stops
        m = np.array([[pose.mDeviceToAbsoluteTracking[r][c] for c in range(4)] for r in range(3)])
        self._last = TrackerSample(self.clock(), poses.join(m[:, 3], Rotation.from_matrix(m[:, :3])))
        return self._last


@dataclass(frozen=True)
class Mounting:
    """Fixed transforms: tracker -> wrist (the strap) and tracking world -> robot base (rotation only)."""

    tracker_to_wrist: np.ndarray
    world_to_base: Rotation

    @cached_property
    def _world_to_base(self) -> tuple[float, float, float, float]:
        x, y, z, w = self.world_to_base.as_quat()
        return (w, x, y, z)

    def wrist_in_base(self, tracker_pose: np.ndarray) -> np.ndarray:
        """The wrist pose with its orientation and position axes expressed in robot-base axes."""
        wrist = poses.compose(tracker_pose, self.tracker_to_wrist)
        q = self._world_to_base
        return join(quat_apply(q, wrist[:3]), quat_mul(q, quat(wrist)))


def make_tracker(config: AnyDexRTManusConfig, faults: FaultLog, clock: Clock) -> TrackerSource:
    """The tracker backend `config.tracker` names (`sim`, `openvr`, `none`), not yet started."""
    if config.tracker == "sim":
        return SimTracker(seed=config.seed, clock=clock)
    if config.tracker == "openvr":
        return OpenVRTracker(config.tracker_serial, faults, clock)
    return NoTracker(clock)
