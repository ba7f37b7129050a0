"""The scripted task stream the simulated glove performs: reach, power grasp, pinches, presses.

Each task is a key pose of the human hand skeleton (joint angles (5, 4), `human.skeleton` layout);
the stream moves between them with minimum-jerk profiles and holds each for a moment, like an
operator demonstrating grasps. Pinch poses are solved on the operator's own skeleton so the true
fingertips touch (`human.pinch`; the glove model then measures them apart, as a real glove does).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.pinch import pinch_poses

MOVE_S = 0.7
HOLD_S = 0.5
_DIP_PER_PIP = 2.0 / 3.0


@dataclass(frozen=True)
class Task:
    name: str
    q: np.ndarray  # (5, 4) joint angles, radians


def _deg(rows: list[list[float]]) -> np.ndarray:
    return np.deg2rad(np.asarray(rows, dtype=np.float64))


def open_hand() -> np.ndarray:
    """Reaching: fingers slightly spread and relaxed, thumb out."""
    return _deg([[0, 20, 5, 5], [5, 10, 10, 5], [0, 10, 10, 5], [-5, 10, 10, 5], [-10, 10, 10, 5]])


def power_grasp() -> np.ndarray:
    """Wrapping a cylinder: fingers curled, thumb across."""
    return _deg([[35, 45, 35, 30], [0, 70, 85, 55], [0, 72, 88, 58], [0, 74, 88, 58], [0, 76, 85, 55]])


def press(finger: int) -> np.ndarray:
    """One finger pushes a button, the others stay relaxed."""
    q = open_hand()
    q[finger, 1:] = np.deg2rad([55.0, 35.0, 35.0 * _DIP_PER_PIP])
    return q


def task_cycle(operator: SimulatedOperator, seed: int) -> list[Task]:
    """One round of the stream, within the operator's ranges; every task returns to the open hand first."""
    rng = np.random.default_rng(seed)
    rest = ("reach", open_hand())
    named = [rest, ("power_grasp", power_grasp())]
    for i in range(1, len(FINGERS)):
        named += [rest, (f"pinch_{FINGERS[i]}", pinch_poses(operator, 1, rng, fingers=(i,))[0])]
    for i in range(1, len(FINGERS)):
        named += [rest, (f"press_{FINGERS[i]}", press(i))]
    return [Task(name, operator.skeleton.clip(q)) for name, q in named]


class TaskStream:
    """Joint angles at any time t >= 0 (seconds), cycling through `task_cycle` forever."""

    def __init__(self, operator: SimulatedOperator, seed: int = 0) -> None:
        self.tasks = task_cycle(operator, seed)
        self.period = len(self.tasks) * (MOVE_S + HOLD_S)

    def task_at(self, t: float) -> Task:
        return self.tasks[int((t % self.period) // (MOVE_S + HOLD_S))]

    def q_at(self, t: float) -> np.ndarray:
        first_cycle = t < self.period
        t = t % self.period
        i = int(t // (MOVE_S + HOLD_S))
        local = t - i * (MOVE_S + HOLD_S)
        # The operator puts the glove on with an open hand: the very first task starts from it, not from
        # the last task of a previous cycle (which would show the engage gate a pressed finger).
        start = self.tasks[0].q if first_cycle and i == 0 else self.tasks[i - 1].q
        goal = self.tasks[i].q
        s = min(local / MOVE_S, 1.0)
        blend = s**3 * (10 - 15 * s + 6 * s**2)  # minimum jerk
        return start + blend * (goal - start)
