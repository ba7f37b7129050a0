"""In-process stand-in for any hand: enabled joints follow their targets with a first-order lag.

A first-order response (time constant τ) is what a position-controlled hand behind a low-pass command
filter looks like from outside (the Wuji SDK's realtime controller filters the same way), so recorded
mock episodes have realistic lag between action and observation. Disabled joints hold still.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.errors import HardwareError


class MockHand:
    """Simulated hand over the hand model's actuated joints."""

    def __init__(
        self,
        lower: np.ndarray,
        upper: np.ndarray,
        start: np.ndarray,
        time_constant_s: float,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self._lower = np.asarray(lower, dtype=float)
        self._upper = np.asarray(upper, dtype=float)
        self._start = np.clip(np.asarray(start, dtype=float), self._lower, self._upper)
        self._tau = time_constant_s
        self._clock = clock
        self._q = self._start.copy()
        self._target = self._start.copy()
        self._time = 0.0
        self._enabled = False

    @property
    def enabled(self) -> bool:
        return self._enabled

    def connect(self) -> None:
        self._q = self._start.copy()
        self._target = self._start.copy()
        self._time = self._clock()
        self._enabled = True

    def read(self) -> np.ndarray:
        self._advance()
        return self._q.copy()

    def send(self, q: np.ndarray) -> None:
        self._advance()
        self._target = np.clip(np.asarray(q, dtype=float), self._lower, self._upper)

    def close(self, disable_joints: bool = True) -> None:
        """Ends the simulation either way: nothing holds a simulated hand once the robot lets go."""
        self._enabled = False

    def _advance(self) -> None:
        if not self._enabled:
            raise HardwareError("The mock hand is disabled; connect the robot again.")
        now = self._clock()
        alpha = 1.0 - math.exp(-max(0.0, now - self._time) / self._tau)
        self._time = now
        self._q = self._q + alpha * (self._target - self._q)
