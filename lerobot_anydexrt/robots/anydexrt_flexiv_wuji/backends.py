"""The two interfaces the robot drives: an arm that takes TCP targets and a hand that takes joint targets.

The robot class owns all safety logic (validation, clamping, velocity limits, fault handling); a backend
only moves hardware (or a simulation) and reports what it measures. Every backend raises
`HardwareError` for a device fault, so the robot can handle all of them one way.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np


@dataclass(frozen=True)
class ArmState:
    """What the arm measures: joint positions (7,) in rad and the TCP pose (7,) [x, y, z, qw, qx, qy, qz]."""

    q: np.ndarray
    tcp: np.ndarray


class ArmBackend(Protocol):
    def connect(self) -> None:
        """Bring the arm into a mode that accepts streamed TCP targets."""

    def read(self) -> ArmState:
        """Measured joint positions and TCP pose."""

    def send(self, pose: np.ndarray) -> None:
        """Stream one TCP target (7,), already validated and limited by the robot."""

    def close(self) -> None:
        """Stop the arm and release the connection; idempotent, also after a failed `connect`."""


class HandBackend(Protocol):
    def connect(self) -> None:
        """Open the device and enable the joints, holding their present positions."""

    def read(self) -> np.ndarray:
        """Measured positions (D,) in rad, in the hand model's joint order."""

    def send(self, q: np.ndarray) -> None:
        """Command joint targets (D,), already validated and clamped by the robot."""

    def close(self, disable_joints: bool = True) -> None:
        """Release the device, disabling the joints first unless told not to; idempotent, also after a
        failed `connect`."""
