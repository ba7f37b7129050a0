"""The simulated operator answering the calibration's prompts, headless (`--teleop.glove=sim`).

`PosingGlove` is a glove source whose hand does what it is told: move to a pose and hold it (with a
physiological tremor, so frames are never bit-identical, as with a living hand), or sweep one digit
through its range. It is measured by a glove session (`human.glove.SimulatedGlove`, the one the `sim`
backend streams from): per-session bias, gain and skeleton errors, per-frame noise and dropped frames,
so the headless calibration's captures and stillness checks see what a real glove would deliver.
`SimPrompter` reads each calibration step and makes the operator perform it the way a person would:
anchors imitated with a few degrees of error (`human.anchors`), pinches solved on the operator's own
skeleton so the true fingertips touch (`human.pinch`), near misses 1.5-3 cm apart, open hands. Everything
runs on a `VirtualClock`, so a full calibration takes seconds and is a pure function of the seed.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.calibration.prompter import Answer, CalibrationAborted, Step
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.anchors import PERFORMANCE_ERROR_DEG
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.pinch import far_poses, hard_negative_poses, pinch_poses
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import session_model
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.ticked import TickedGlove

MOVE_S = 0.6  # time to reach a prompted pose
TREMOR_RAD = np.deg2rad(0.25)
SWEEP_HZ = np.array([0.17, 0.29, 0.41, 0.53])  # incommensurate: the sweep fills the digit's range


class VirtualClock:
    """A clock that only moves when slept on: the headless flow's time."""

    def __init__(self, start: float = 0.0) -> None:
        self.now = start

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += max(seconds, 0.0)


def _min_jerk(s: np.ndarray | float) -> np.ndarray | float:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


@dataclass(frozen=True)
class _Segment:
    start: float
    origin: np.ndarray  # (5, 4) pose when the segment began
    goal: np.ndarray | None  # hold pose, or None for a sweep of `digit`
    digit: int = 0


class PosingGlove(TickedGlove):
    """The glove `session` worn by its operator, who moves as `perform` / `explore` say; frames at `rate` Hz.

    `sim_glove_session(preset, seed)` is the `sim` backend's glove; the `ideal` preset measures the true
    keypoints (only for tests of the flow's own logic).
    """

    def __init__(self, session: SimulatedGlove, rate: float, clock: VirtualClock, seed: int = 0) -> None:
        super().__init__(rate, clock)
        self.operator = session.operator
        self.seed = seed
        self.glove_model = session_model(session)
        neutral = self.operator.skeleton.neutral_q()
        self._segments = [_Segment(clock(), neutral, neutral)]

    def pose_at(self, t: float) -> np.ndarray:
        """The operator's true joint angles (5, 4) at clock time t (without tremor)."""
        seg = (
            next(s for s in reversed(self._segments) if s.start <= t)
            if t >= self._segments[0].start
            else self._segments[0]
        )
        sk, local = self.operator.skeleton, t - seg.start
        blend = _min_jerk(local / MOVE_S)
        if seg.goal is not None:
            return seg.origin + blend * (seg.goal - seg.origin)
        lo, hi = sk.lower[seg.digit], sk.upper[seg.digit]
        phase = 2 * np.pi * SWEEP_HZ * local - np.pi / 2  # starts at the low end of each joint
        sweep = seg.origin.copy()
        sweep[seg.digit] = lo + (hi - lo) * 0.5 * (1 + np.sin(phase))
        if seg.digit > 0:  # people cannot move the DIP on its own
            sweep[seg.digit, 3] = np.clip(self.operator.dip_pip_ratio * sweep[seg.digit, 2], lo[3], hi[3])
        return seg.origin + blend * (sweep - seg.origin)

    def _go(self, goal: np.ndarray | None, digit: int = 0) -> None:
        now = self.clock()
        self._segments = [s for s in self._segments if s.start <= now]
        self._segments.append(_Segment(now, self.pose_at(now), goal, digit))

    def perform(self, q: np.ndarray) -> None:
        """Move to pose q (5, 4) (clipped into the operator's range) and hold it."""
        self._go(self.operator.skeleton.clip(q))

    def explore(self, digit: int) -> None:
        """Sweep `digit` through its range until told otherwise."""
        self._go(None, digit)

    def points_at(self, tick: int) -> np.ndarray | None:
        assert self._t0 is not None
        rng = np.random.default_rng((self.seed, tick))
        q = self.pose_at(self._t0 + tick / self.rate) + rng.normal(0.0, TREMOR_RAD, (5, 4))
        return self.glove_model(self.operator.skeleton.clip(q), rng)


class SimPrompter:
    """Answers every prompt by making the simulated operator perform the step, then captures."""

    def __init__(
        self,
        glove: PosingGlove,
        clock: VirtualClock,
        seed: int = 0,
        max_rejections: int = 3,
        log: Callable[[str], None] | None = None,
    ) -> None:
        self.glove = glove
        self.clock = clock
        self.rng = np.random.default_rng((seed, 7))
        self.max_rejections = max_rejections
        self.log = log or (lambda message: None)
        self._rejections: dict[str, int] = {}

    def ask(self, step: Step, position: int, total: int) -> Answer:
        op = self.glove.operator
        if step.kind == "explore":
            self.glove.explore(FINGERS.index(step.finger))
        elif step.kind == "anchor":
            assert step.target is not None, "anchor steps carry a target pose"
            self.glove.perform(step.target + np.deg2rad(self.rng.normal(0.0, PERFORMANCE_ERROR_DEG, (5, 4))))
        elif step.kind == "pinch":
            self.glove.perform(pinch_poses(op, 1, self.rng, fingers=(FINGERS.index(step.finger),))[0])
        elif step.kind == "near":
            self.glove.perform(hard_negative_poses(op, 1, self.rng)[0])
        else:  # open hand, fingers apart, a little different every time
            self.glove.perform(far_poses(op, 1, self.rng)[0])
        if step.kind != "explore":
            self.clock.sleep(MOVE_S + 0.2)  # reach the pose and settle before capturing
        return Answer.CAPTURE

    def rejected(self, step: Step, reason: str) -> None:
        count = self._rejections[step.label] = self._rejections.get(step.label, 0) + 1
        self.log(f"{step.label}: {reason}")
        if count >= self.max_rejections:
            raise CalibrationAborted(
                f"The simulated operator's capture of {step.label} was refused {count} times: {reason}"
            )

    def info(self, message: str) -> None:
        self.log(message)
