"""Simulated glove: a simulated operator performing the scripted task stream, seen through a glove model.

The operator (`SimulatedOperator` 0 of population `seed`) performs the task stream, which gives its
true joint angles at each glove tick; the glove model turns them into what a glove would report. The
default model is one `human.glove.SimulatedGlove` session (`--teleop.glove_preset`, default `manus`):
per-session joint bias and gain, a slightly wrong skeleton and a misaligned sensor frame, per-frame
joint noise and keypoint jitter, and dropped frames. The true pose and the dropped ticks are a pure
function of (seed, tick); the per-frame noise follows the session's own stream, so a run repeats
whenever the glove is polled at the same ticks (an injected clock).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.human.glove import DEFAULT_PRESET, SimulatedGlove
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.sides import mirror_points

from .base import Clock
from .tasks import TaskStream
from .ticked import TickedGlove

# Measures true joint angles (5, 4) into keypoints (21, 3), or None for a dropped frame.
GloveModel = Callable[[np.ndarray, np.random.Generator], np.ndarray | None]


def sim_glove_session(preset: str = DEFAULT_PRESET, seed: int = 0) -> SimulatedGlove:
    """The glove session the `sim` backend streams from for `seed`; the default retargeter is trained on it."""
    return SimulatedGlove(SimulatedOperator.create(0, population_seed=seed), preset, seed=seed)


def session_model(glove: SimulatedGlove) -> GloveModel:
    """A `GloveModel` of one glove session: a tick is dropped with the preset's rate (drawn from the tick's
    generator, so the same ticks drop every run), otherwise measured by `glove.keypoints`."""

    def measure(q: np.ndarray, rng: np.random.Generator) -> np.ndarray | None:
        if rng.random() < glove.preset.drop_rate:
            return None
        return glove.keypoints(q[None])[0]

    return measure


class SimGlove(TickedGlove):
    """The `sim` backend: `rate` Hz frames of the task stream, measured by `glove_model` (default: the
    `preset` glove session of `seed`), worn on the `side` hand (a left hand's frames: the mirror image)."""

    def __init__(
        self,
        rate: float = 100.0,
        seed: int = 0,
        glove_model: GloveModel | None = None,
        clock: Clock = time.monotonic,
        preset: str = DEFAULT_PRESET,
        side: str = "right",
    ) -> None:
        super().__init__(rate, clock)
        self.seed = seed
        self.side = side
        session = sim_glove_session(preset, seed)
        self.operator = session.operator
        self.skeleton = self.operator.skeleton
        self.stream = TaskStream(self.operator, seed)
        self.glove_model = glove_model or session_model(session)

    def points_at(self, tick: int) -> np.ndarray | None:
        rng = np.random.default_rng((self.seed, tick))
        points = self.glove_model(self.stream.q_at(tick / self.rate), rng)
        return mirror_points(points) if self.side == "left" and points is not None else points
