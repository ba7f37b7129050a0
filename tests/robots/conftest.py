"""Shared fixtures of the robot tests: a controllable clock and a private virtual CAN channel."""

from __future__ import annotations

import uuid

import pytest


class FakeClock:
    """A monotonic clock the test advances by hand."""

    def __init__(self, start: float = 100.0) -> None:
        self.now = start

    def __call__(self) -> float:
        return self.now

    def advance(self, seconds: float) -> None:
        self.now += seconds


@pytest.fixture
def clock() -> FakeClock:
    return FakeClock()


@pytest.fixture
def channel() -> str:
    """A virtual CAN channel no other test shares (python-can's virtual buses meet by channel name)."""
    return f"anydexrt-test-{uuid.uuid4().hex[:8]}"
