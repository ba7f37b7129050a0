"""Simulated glove: a simulated operator performing the scripted task stream, seen through a glove model.

The operator (`SimulatedOperator` 0 of population `seed`) performs the task stream, which gives its
true joint angles at each glove tick; the glove model turns them into what a glove would report
(noisy, biased, sometimes dropped). Frames are a pure function of (seed, tick), so runs repeat.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.human.operator import SimulatedOperator

from .base import Clock
from .tasks import TaskStream
from .ticked import TickedGlove

# Measures true joint angles (5, 4) into keypoints (21, 3), or None for a dropped frame.
GloveModel = Callable[[np.ndarray, np.random.Generator], np.ndarray | None]


class SimGlove(TickedGlove):
    """The `sim` backend: `rate` Hz frames of the task stream, measured by `glove_model`."""

    def __init__(
        self,
        rate: float = 100.0,
        seed: int = 0,
        glove_model: GloveModel | None = None,
        clock: Clock = time.monotonic,
    ) -> None:
        super().__init__(rate, clock)
        self.seed = seed
        self.operator = SimulatedOperator.create(0, population_seed=seed)
        self.skeleton = self.operator.skeleton
        self.stream = TaskStream(self.operator, seed)
        self.glove_model = glove_model or (lambda q, rng: self.skeleton.forward(q))

    def points_at(self, tick: int) -> np.ndarray | None:
        rng = np.random.default_rng((self.seed, tick))
        return self.glove_model(self.stream.q_at(tick / self.rate), rng)
