"""Clock-driven glove sources: frame `k` exists from `t0 + k / rate` on, computed when polled.

The simulated and replay backends need no thread: polling derives the newest tick from the clock, so
a test that injects a clock gets the exact same frames every run, and a slow control loop never makes
the glove "fall behind".
"""

from __future__ import annotations

import abc
import math
import time

import numpy as np

from .base import Clock, GloveSource
from .frame import GloveFrame

# How far back to look for a frame when the newest ticks were dropped by the glove model.
_MAX_DROPPED = 64


class TickedGlove(GloveSource):
    """A source whose frames are a function of the tick index; subclasses implement `points_at`."""

    def __init__(self, rate: float, clock: Clock = time.monotonic) -> None:
        super().__init__(clock)
        if rate <= 0:
            raise ValueError("glove rate must be positive")
        self.rate = rate
        self._t0: float | None = None
        self._cache: GloveFrame | None = None

    @property
    def last_tick(self) -> int | None:
        """The last tick that has frames, or None for an endless source."""
        return None

    @abc.abstractmethod
    def points_at(self, tick: int) -> np.ndarray | None:
        """The (21, 3) / (5, 3) points of frame `tick`, or None when that frame was dropped."""

    def start(self) -> None:
        self._t0 = self.clock()
        self._cache = None

    def stop(self) -> None:
        self._t0 = None

    def latest(self) -> GloveFrame | None:
        if self._t0 is None:
            return None
        tick = math.floor((self.clock() - self._t0) * self.rate)
        if self.last_tick is not None:
            tick = min(tick, self.last_tick)  # a finished recording goes stale instead of repeating
        if self._cache is not None and self._cache.seq == tick:
            return self._cache
        for k in range(tick, max(tick - _MAX_DROPPED, -1), -1):
            if self._cache is not None and k <= self._cache.seq:
                return self._cache
            points = self.points_at(k)
            if points is not None:
                stamp = self._t0 + k / self.rate
                self._cache = GloveFrame(stamp, stamp, k, points)
                return self._cache
        return self._cache
