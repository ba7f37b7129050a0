"""Fingertip responses: what a retargeter does to the robot fingertips, at the level being scored.

Every metric here asks one question of a method: given human fingertips, where do the robot fingertips go
(and, for local motion consistency, how are they oriented)? A `Respond` callable answers it, so the same
metric code scores the AnyDexRT mapper, its full pipeline and every baseline:

    respond(x (N, 5, 3), state, with_frames) -> (tips (N, F, 3), frames (N, F, 3, 3) | None, state)

`state` is what the method needs to continue from a sample (for a solver: its joint solution, used as the
warm start of the perturbed solve) or None; it has one row per sample (an array, or an object with `len`
and `take(rows)`), so a metric can repeat rows to match a batch of perturbed inputs. `with_frames=False`
lets a metric skip the frame look-up for perturbed inputs, whose frames are never used.

Robot finger j answers to human finger j (`lerobot_anydexrt.frames.FINGERS` order); a 4-finger hand
has thumb, index, middle, ring.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from scipy.spatial import cKDTree

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.metrics._checks import checked, checked_frames

Respond = Callable[[np.ndarray, Any, bool], tuple[np.ndarray, np.ndarray | None, Any]]
Retarget = Callable[[np.ndarray, Any], np.ndarray | tuple[np.ndarray, Any]]


class ForwardHand(Protocol):
    """The part of a hand model the end-to-end level needs (`HandModel` satisfies it)."""

    fingers: tuple[str, ...]

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...


def end_to_end(retarget: Retarget, hand: ForwardHand) -> Respond:
    """Score what the robot actually does: fingertips and frames of `hand.forward(retarget(x, q_init))`.

    The offline protocol: unperturbed samples are solved with `q_init=None` (the method's fixed initial
    guess); a perturbed sample is warm-started from its unperturbed sample's solution, which the state
    carries. A method that carries more than its joints from frame to frame returns `(q, state)` and is
    given that state back (the AnyDexRT runtime's `step_batch`).
    """
    fingers = tuple(hand.fingers)
    if not 1 <= len(fingers) <= len(FINGERS) or fingers != FINGERS[: len(fingers)]:
        raise AnyDexRTError(
            f"the hand's fingers {fingers} must be a prefix of {FINGERS} so robot finger j answers human finger j."
        )

    def respond(x: np.ndarray, state: Any, with_frames: bool):
        out = retarget(x, state)
        q, state = out if isinstance(out, tuple) else (out, out)
        q = checked("the retargeter's joint output", q, (len(x), None))
        tips, frames = hand.forward(q)
        return np.asarray(tips), (np.asarray(frames) if with_frames else None), state

    return respond


def mapper_level(
    map_fn: Callable[[np.ndarray], np.ndarray], robot_tips: np.ndarray, robot_frames: np.ndarray
) -> Respond:
    """Score a fingertip mapper before its solver: tips are the mapped points `map_fn(x)` (N, F, 3).

    A mapped point has no orientation, so its frame is that of the nearest robot sample of the same finger
    (`robot_tips` (M, F, 3), `robot_frames` (M, F, 3, 3), e.g. a `SampleTable`), as the paper's loss does.
    """
    tips = checked("robot_tips", robot_tips, ("M", None, 3))
    n_fingers = tips.shape[1]
    frames = checked_frames("robot_frames", robot_frames, (len(tips), n_fingers, 3, 3))
    trees = [cKDTree(tips[:, j], balanced_tree=False) for j in range(n_fingers)]  # faster build

    def respond(x: np.ndarray, state: None, with_frames: bool):
        mapped = checked("the mapper's output", map_fn(x), (len(x), n_fingers, 3))
        if not with_frames:
            return mapped, None, None
        nearest = np.stack([trees[j].query(mapped[:, j])[1] for j in range(n_fingers)], axis=1)
        return mapped, frames[nearest, np.arange(n_fingers)], None

    return respond


def respond_tips(respond: Respond, human_tips: np.ndarray) -> np.ndarray:
    """Robot fingertips (N, F, 3) for human fingertips (N, 5, 3): the points coverage and pinch score."""
    x = checked("human_tips", human_tips, ("N", 5, 3))
    tips, _, _ = respond(x, None, False)
    return checked_robot_tips(tips, len(x))


def checked_robot_tips(tips: object, n: int, n_fingers: int | None = None) -> np.ndarray:
    """A response's fingertips as (n, F, 3) float64, with F robot fingers (at most 5) or exactly `n_fingers`."""
    array = checked("the retargeted fingertips", tips, (n, n_fingers, 3))
    if not 1 <= array.shape[1] <= len(FINGERS):
        raise AnyDexRTError(f"the retargeted fingertips have {array.shape[1]} fingers; expected 1 to 5.")
    return array
