"""Fault bookkeeping shared by the teleoperator and the robot: count every fault, log each kind once.

Both devices run inside a 100 Hz loop; a glove that sends garbage or a bus that keeps timing out would
otherwise flood the log. One warning per kind tells the operator what is wrong, the counters tell a
test (or the session summary) how often. Thread-safe because the live glove's receiver thread reports
into the same log as the control loop.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter


class FaultLog:
    """Counts faults by kind (`glove.nan`, `action.nonfinite`, ...) and warns on the first of each.

    `logger` is the device's logger; `source` names the device in the warning (`teleop`, the robot).
    """

    def __init__(self, logger: logging.Logger, source: str) -> None:
        self._logger = logger
        self._source = source
        self._counts: Counter[str] = Counter()
        self._lock = threading.Lock()

    def report(self, kind: str, detail: str = "") -> None:
        with self._lock:
            self._counts[kind] += 1
            first = self._counts[kind] == 1
        if first:
            suffix = f": {detail}" if detail else ""
            self._logger.warning("%s fault %s%s (further ones are only counted)", self._source, kind, suffix)

    def count(self, kind: str) -> int:
        with self._lock:
            return self._counts[kind]

    def counts(self) -> dict[str, int]:
        with self._lock:
            return dict(self._counts)
