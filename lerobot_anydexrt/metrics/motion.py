"""Motion consistency (GMC, LMC) exactly as the AnyDexRT paper defines it, for any fingertip response.

Perturbation protocol: for each human sample x, finger i and unit direction d, only finger i's human tip
moves, x + eps d e_i, and the robot fingertip i's response delta = g_i(x + eps d e_i) - g_i(x) is compared
with d:

    GMC = 100 mean cos(d, delta)                      (shared wrist frame: needs a calibrated setting)
    LMC = 100 mean cos(T_H(x)^T d, T_R(x)^T delta)    (each side in its own fingertip frame)

A response shorter than `zero_tol` counts as cosine 0 (and is reported per finger); cosines are averaged
per finger first, then over fingers, identically for every method. Directions are random unit vectors
by default; `human_motion_directions` gives the on-manifold variant (directions the operator's own data
moves in near each sample). `frame_to_frame_consistency` replaces eps d by recorded motion x(t+1) - x(t).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.metrics._checks import checked, checked_frames
from lerobot_anydexrt.metrics.response import Respond, checked_robot_tips

# A robot fingertip that moves less than this (metres) has not responded: cosine 0.
ZERO_RESPONSE_M = 1e-7
# Recorded human motions shorter than this (metres; duplicate glove frames) carry no direction.
MIN_HUMAN_MOTION_M = 1e-7
# Rows per call of the response, bounding the memory of a solver or FK on perturbed batches.
BATCH_ROWS = 16_384


@dataclass(frozen=True)
class MotionResult:
    """GMC / LMC in percent (100 x mean cosine), overall and per robot finger."""

    fingers: tuple[str, ...]
    gmc: float
    lmc: float
    per_finger_gmc: np.ndarray  # (F,) percent
    per_finger_lmc: np.ndarray  # (F,) percent
    zero_response: np.ndarray  # (F,) fraction of responses shorter than the zero threshold
    n: np.ndarray  # (F,) cosines averaged per finger
    eps: float | None  # perturbation size in metres; None for recorded frame-to-frame motion

    def summary(self) -> dict[str, Any]:
        """Plain floats for reports and JSON."""
        per_finger = {
            finger: {
                "gmc": float(self.per_finger_gmc[j]),
                "lmc": float(self.per_finger_lmc[j]),
                "zero_response": float(self.zero_response[j]),
                "n": int(self.n[j]),
            }
            for j, finger in enumerate(self.fingers)
        }
        return {"gmc": self.gmc, "lmc": self.lmc, "eps": self.eps, "per_finger": per_finger}


def motion_consistency(
    respond: Respond,
    human_tips: np.ndarray,
    human_frames: np.ndarray,
    eps: float = 0.005,
    n_dirs: int = 4,
    seed: int = 0,
    directions: str | np.ndarray = "random",
    zero_tol: float = ZERO_RESPONSE_M,
) -> MotionResult:
    """GMC and LMC under the perturbation protocol.

    human_tips (N, 5, 3), human_frames (N, 5, 3, 3) in the wrist frame; `eps` in metres (report 0.001 and
    0.01 beside the 0.005 default for sensitivity). `directions`: "random" (`n_dirs` seeded uniform unit
    vectors per sample and finger), or an array of directions, (K, 3) shared by all samples or
    (N, 5, K, 3) per sample and human finger (e.g. from `human_motion_directions`), normalised here
    (`n_dirs` is then unused).
    Only the first F human fingers count for an F-finger robot.
    """
    x = checked("human_tips", human_tips, ("N", 5, 3))
    n = len(x)
    human_frames = checked_frames("human_frames", human_frames, (n, 5, 3, 3))
    if not eps > 0:
        raise AnyDexRTError(f"eps must be a positive perturbation size in metres, got {eps}.")
    tips0, frames0, state = _base_response(respond, x)
    n_fingers = tips0.shape[1]
    d = _unit_directions(directions, n, n_fingers, n_dirs, seed)
    n_k = d.shape[2]

    # Row (s, i, k) of the perturbed batch moves only finger i of sample s, by eps d[s, i, k].
    perturbed = np.broadcast_to(x[:, None, None], (n, n_fingers, n_k, 5, 3)).copy()
    s_idx, f_idx, k_idx = np.ix_(np.arange(n), np.arange(n_fingers), np.arange(n_k))
    perturbed[s_idx, f_idx, k_idx, f_idx] += eps * d
    rows = np.repeat(np.arange(n), n_fingers * n_k)
    tips = _respond_rows(respond, perturbed.reshape(-1, 5, 3), _state_rows(state, rows, n), n_fingers)
    tips = tips.reshape(n, n_fingers, n_k, n_fingers, 3)[s_idx, f_idx, k_idx, f_idx]
    delta = tips - tips0[:, :, None]

    g, local, zero = _cosines(d, delta, human_frames[:, :n_fingers, None], frames0[:, :, None], zero_tol)

    def by_finger(a: np.ndarray) -> np.ndarray:  # (N, F, K) -> observations (N K, F)
        return a.transpose(0, 2, 1).reshape(-1, n_fingers)

    return _aggregate(by_finger(g), by_finger(local), by_finger(zero), np.ones((n * n_k, n_fingers), bool), eps)


def frame_to_frame_consistency(
    respond: Respond,
    human_tips: np.ndarray,
    human_frames: np.ndarray,
    episodes: np.ndarray | None = None,
    min_motion: float = MIN_HUMAN_MOTION_M,
    zero_tol: float = ZERO_RESPONSE_M,
) -> MotionResult:
    """GMC and LMC on a recorded trajectory: eps d becomes the recorded motion x(t+1) - x(t).

    human_tips (T, 5, 3), human_frames (T, 5, 3, 3) in recording order; `episodes` (T,) labels, so pairs
    across an episode boundary are skipped. The robot response is g(x(t+1)) - g(x(t)), the solve of
    frame t+1 warm-started from frame t's solution (as the perturbation protocol does). A finger's pairs
    with human motion below `min_motion` (duplicate frames) are skipped. Evaluate with temporal filters
    off: they change this number a lot.
    """
    x = checked("human_tips", human_tips, ("T", 5, 3))
    human_frames = checked_frames("human_frames", human_frames, (len(x), 5, 3, 3))
    t = _consecutive_pairs(len(x), episodes)
    tips0, frames0, state = _base_response(respond, x)
    n_fingers = tips0.shape[1]
    tips1 = _respond_rows(respond, x[t + 1], _state_rows(state, t, len(x)), n_fingers)

    human = x[t + 1, :n_fingers] - x[t, :n_fingers]
    valid = np.linalg.norm(human, axis=-1) > min_motion
    still = [FINGERS[j] for j in range(n_fingers) if not valid[:, j].any()]
    if still:
        raise AnyDexRTError(
            f"finger(s) {', '.join(still)} never move in the trajectory; give a recording where they do."
        )
    g, local, zero = _cosines(human, tips1 - tips0[t], human_frames[t, :n_fingers], frames0[t], zero_tol)
    return _aggregate(g, local, zero, valid, None)


def human_motion_directions(
    points: np.ndarray,
    trajectory: np.ndarray,
    n_dirs: int = 4,
    episodes: np.ndarray | None = None,
    min_motion: float = MIN_HUMAN_MOTION_M,
) -> np.ndarray:
    """On-manifold perturbation directions (N, 5, K, 3): how the human moves near each sample.

    For each finger, the unit frame-to-frame displacements of the `n_dirs` trajectory samples whose tip
    (of that finger) is nearest to the point's tip. points (N, 5, 3); trajectory (T, 5, 3) in recording
    order (it may be the points themselves); `episodes` (T,) as in `frame_to_frame_consistency`.
    """
    points = checked("points", points, ("N", 5, 3))
    trajectory = checked("trajectory", trajectory, ("T", 5, 3))
    _check_n_dirs(n_dirs)
    t = _consecutive_pairs(len(trajectory), episodes)
    out = np.empty((len(points), 5, n_dirs, 3))
    for i, finger in enumerate(FINGERS):
        motion = trajectory[t + 1, i] - trajectory[t, i]
        length = np.linalg.norm(motion, axis=-1)
        moving = length > min_motion
        if moving.sum() < n_dirs:
            raise AnyDexRTError(
                f"the trajectory has {moving.sum()} {finger} motions, fewer than n_dirs={n_dirs}; "
                "give a longer recording."
            )
        tree = cKDTree(trajectory[t[moving], i])
        _, nearest = tree.query(points[:, i], k=n_dirs)
        out[:, i] = (motion[moving] / length[moving, None])[nearest.reshape(len(points), n_dirs)]
    return out


def _consecutive_pairs(n_frames: int, episodes: np.ndarray | None) -> np.ndarray:
    """Indices t (P,) such that frames t and t+1 are consecutive in the same episode."""
    t = np.arange(n_frames - 1)
    if episodes is not None:
        labels = np.asarray(episodes)
        if labels.shape != (n_frames,):
            raise AnyDexRTError(f"episodes must have shape ({n_frames},), one label per frame, got {labels.shape}.")
        t = t[labels[1:] == labels[:-1]]
    if t.size == 0:
        raise AnyDexRTError("the trajectory has no pair of consecutive frames in one episode; give at least two.")
    return t


def _base_response(respond: Respond, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, Any]:
    tips, frames, state = respond(x, None, True)
    tips = checked_robot_tips(tips, len(x))
    frames = checked_frames("the retargeted fingertip frames", frames, (len(x), tips.shape[1], 3, 3))
    return tips, frames, state


def _select(state: Any, rows: np.ndarray | slice) -> Any:
    """Rows of a response state: an array, or an object with `take(rows)` (None stays None)."""
    if state is None:
        return None
    if hasattr(state, "take") and not isinstance(state, np.ndarray):
        return state.take(rows)
    return np.asarray(state)[rows]


def _state_rows(state: Any, rows: np.ndarray, n: int) -> Any:
    """The warm-start state for each perturbed row (None stays None)."""
    if state is not None and len(state) != n:
        raise AnyDexRTError(f"the response state has {len(state)} rows for {n} samples; it needs one per sample.")
    return _select(state, rows)


def _respond_rows(respond: Respond, x: np.ndarray, state: Any, n_fingers: int) -> np.ndarray:
    """Fingertips for a large batch of inputs, in bounded chunks."""
    chunks = []
    for start in range(0, len(x), BATCH_ROWS):
        part = slice(start, start + BATCH_ROWS)
        tips, _, _ = respond(x[part], _select(state, part), False)
        chunks.append(checked_robot_tips(tips, len(x[part]), n_fingers))
    return np.concatenate(chunks)


def _check_n_dirs(n_dirs: int) -> None:
    if not (isinstance(n_dirs, (int, np.integer)) and n_dirs >= 1):
        raise AnyDexRTError(f"n_dirs must be a positive integer, got {n_dirs!r}.")


def _unit_directions(directions: str | np.ndarray, n: int, n_fingers: int, n_dirs: int, seed: int) -> np.ndarray:
    """Unit perturbation directions (N, F, K, 3)."""
    if isinstance(directions, str):
        if directions != "random":
            raise AnyDexRTError(f"directions must be 'random' or an array of directions, got {directions!r}.")
        _check_n_dirs(n_dirs)
        d = np.random.default_rng(seed).normal(size=(n, n_fingers, n_dirs, 3))
    elif np.ndim(directions) == 2:
        shared = checked("directions", directions, ("K", 3))
        d = np.broadcast_to(shared, (n, n_fingers, *shared.shape))
    else:
        d = checked("directions", directions, (n, 5, "K", 3))[:, :n_fingers]
    length = np.linalg.norm(d, axis=-1, keepdims=True)
    if length.min() < 1e-12:
        raise AnyDexRTError("directions contain a zero vector; every perturbation needs a direction.")
    return d / length


def _cosines(
    human: np.ndarray, robot: np.ndarray, human_frames: np.ndarray, robot_frames: np.ndarray, zero_tol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Global and local cosines and the zero-response mask for motion pairs (..., 3) and frames (..., 3, 3).

    Frames are rotations, so local coordinates R^T v keep the norms and the global norms serve both.
    """
    robot_len = np.linalg.norm(robot, axis=-1)
    zero = robot_len < zero_tol
    norm = np.maximum(np.linalg.norm(human, axis=-1), 1e-300) * np.where(zero, 1.0, robot_len)
    gmc = np.einsum("...k,...k->...", human, robot) / norm
    local_h = np.einsum("...ki,...k->...i", human_frames, human)
    local_r = np.einsum("...ki,...k->...i", robot_frames, robot)
    lmc = np.einsum("...i,...i->...", local_h, local_r) / norm
    return np.where(zero, 0.0, gmc), np.where(zero, 0.0, lmc), zero


def _aggregate(
    gmc: np.ndarray, lmc: np.ndarray, zero: np.ndarray, valid: np.ndarray, eps: float | None
) -> MotionResult:
    """Per-finger means over valid observations (S, F), then the unweighted mean over fingers."""
    count = valid.sum(axis=0)
    per_g = 100.0 * np.where(valid, gmc, 0.0).sum(axis=0) / count
    per_l = 100.0 * np.where(valid, lmc, 0.0).sum(axis=0) / count
    return MotionResult(
        fingers=FINGERS[: gmc.shape[1]],
        gmc=float(per_g.mean()),
        lmc=float(per_l.mean()),
        per_finger_gmc=per_g,
        per_finger_lmc=per_l,
        zero_response=(zero & valid).sum(axis=0) / count,
        n=count,
        eps=eps,
    )
