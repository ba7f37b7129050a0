"""The glove-source interface the teleoperator polls: start, stop, latest frame, freshness.

Polling (rather than callbacks) keeps the control loop in charge of timing: a source never blocks
`get_action()`, it only answers "what is the newest frame you trust, and how old is it".
"""

from __future__ import annotations

import abc
import math
import time
from collections.abc import Callable

from .frame import GloveFrame

Clock = Callable[[], float]


class GloveSource(abc.ABC):
    """A glove backend. `clock` is the host clock that stamps `GloveFrame.host_time`."""

    def __init__(self, clock: Clock = time.monotonic) -> None:
        self.clock = clock

    @abc.abstractmethod
    def start(self) -> None:
        """Open the device or stream; raise `HardwareError` when it cannot be opened."""

    @abc.abstractmethod
    def stop(self) -> None:
        """Release the device; safe to call twice."""

    @abc.abstractmethod
    def latest(self) -> GloveFrame | None:
        """The newest valid frame, or None before the first one."""

    def age(self) -> float:
        """Seconds since the newest frame arrived (inf before the first)."""
        frame = self.latest()
        return math.inf if frame is None else self.clock() - frame.host_time
