"""Prompt wake-ups for LeRobot's control loop while a robot is connected (Linux).

LeRobot's loops (`lerobot-record`, `lerobot-rollout`) sleep `1/fps - work` each step with `time.sleep` and
never catch up, so every microsecond the kernel adds when waking the loop is lost from the episode. Two
standard real-time settings cut that delay: the calling thread's timer slack at 1 ns (`prctl`, needs no
privilege), and a PM-QoS CPU wake-up latency of 0 µs (`/dev/cpu_dma_latency`, held open while connected,
writable by root or through a udev rule: docs/teleop-recording.md). Both are reference-counted across robots (two arms
of one process share them) and undone when the last one disconnects.
"""

from __future__ import annotations

import ctypes
import logging
import os
import platform
import struct
import threading
from pathlib import Path

logger = logging.getLogger(__name__)

PM_QOS_DEVICE = Path("/dev/cpu_dma_latency")
_PR_SET_TIMERSLACK, _PR_GET_TIMERSLACK = 29, 30


class PromptWakeups:
    """Reference-counted hold of 1 ns timer slack and a 0 µs CPU latency request for this process."""

    def __init__(self, qos_device: Path = PM_QOS_DEVICE) -> None:
        self._qos_device = qos_device
        self._lock = threading.Lock()
        self._holders = 0
        self._qos_fd: int | None = None
        self._saved_slack: int | None = None
        self._warned = False

    @property
    def held(self) -> bool:
        return self._holders > 0

    def acquire(self) -> None:
        """Ask for prompt wake-ups (first holder applies them); a setting the OS refuses is logged, not raised."""
        with self._lock:
            self._holders += 1
            if self._holders == 1 and platform.system() == "Linux":
                self._saved_slack = _set_timer_slack(1)
                self._qos_fd = self._open_qos()

    def release(self) -> None:
        """Drop one hold; the last one restores the timer slack and closes the latency request."""
        with self._lock:
            if self._holders == 0:
                return
            self._holders -= 1
            if self._holders:
                return
            if self._saved_slack is not None:
                _set_timer_slack(self._saved_slack)
                self._saved_slack = None
            if self._qos_fd is not None:
                os.close(self._qos_fd)
                self._qos_fd = None

    def _open_qos(self) -> int | None:
        try:
            fd = os.open(self._qos_device, os.O_WRONLY)
        except OSError as exc:
            if not self._warned:
                self._warned = True
                logger.warning(
                    "Cannot hold the CPUs' wake-up latency low (%s: %s), so LeRobot's 100 Hz loop may run 1-2 %% "
                    "slow; grant write access to it (docs/teleop-recording.md, Loop timing) or set "
                    "--robot.prompt_wakeups=false to silence this.",
                    self._qos_device,
                    exc.strerror or exc,
                )
            return None
        os.write(fd, struct.pack("i", 0))
        return fd


def _set_timer_slack(nanoseconds: int) -> int | None:
    """Set the calling thread's timer slack; returns the previous value, None where prctl is unavailable."""
    try:
        prctl = ctypes.CDLL(None, use_errno=True).prctl
    except (OSError, AttributeError):
        return None
    previous = prctl(_PR_GET_TIMERSLACK, 0, 0, 0, 0)
    if previous < 0 or prctl(_PR_SET_TIMERSLACK, nanoseconds, 0, 0, 0) != 0:
        return None
    return previous


PROCESS_WAKEUPS = PromptWakeups()
