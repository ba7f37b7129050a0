"""Fault bookkeeping: every rejected input is counted, and each kind is logged once.

The control loop runs at 100 Hz; a glove that sends garbage would otherwise flood the log. One
warning per kind tells the operator what is wrong, the counters tell a test (or the episode summary)
how often. Thread-safe because the live receiver thread reports into the same log.
"""

from __future__ import annotations

import logging
import threading
from collections import Counter

logger = logging.getLogger("lerobot_anydexrt.teleop")


class FaultLog:
    """Counts faults by kind (`glove.nan`, `tracker.lost`, ...) and warns on the first of each."""

    def __init__(self) -> None:
        self._counts: Counter[str] = Counter()
        self._lock = threading.Lock()

    def report(self, kind: str, detail: str = "") -> None:
        with self._lock:
            self._counts[kind] += 1
            first = self._counts[kind] == 1
        if first:
            logger.warning("teleop fault %s%s (further ones are only counted)", kind, f": {detail}" if detail else "")

    def count(self, kind: str) -> int:
        with self._lock:
            return self._counts[kind]

    def counts(self) -> dict[str, int]:
        with self._lock:
            return dict(self._counts)
