"""Labelled pinch and non-pinch poses for the contact classifier, with exact true contact geometry.

A pinch pose brings the thumb tip onto one finger's tip (within `TOUCH_TOLERANCE_M`): the thumb's and
that finger's joints (its DIP following PIP) are solved together by bounded least squares from a relaxed
start, for a whole batch at once. A weak term turns the pads toward each other; the model's thumb cannot
fully oppose them (median pad-normal cosine about 0.2 for the index, 0.7 for the pinky, where -1 is
facing; MyoHand has the same limit), so thumb orientation in pinch poses is approximate while the tip
contact is exact. Non-pinch poses keep
every thumb-finger pair more than `NON_PINCH_MIN_M` apart; hard negatives hover one finger 1.5-3 cm from
the thumb, the range a glove's measurement error blurs with real contact. Labels always come from the
true keypoints (`pinch_labels`), never from how a pose was made.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.frames import MEDIAPIPE_TIPS
from lerobot_anydexrt.human.operator import (
    SimulatedOperator,
    exploration_poses,
    synergy_poses,
    uniform_poses,
)

# A pair is labelled pinching below this true tip distance: the evaluation's pinch frame (`metrics.pinch`),
# so the classifier learns the frames it is scored on; hard negatives start there.
CONTACT_DISTANCE_M = 0.015
TOUCH_TOLERANCE_M = 0.002  # how close a solved pinch brings the tips
NON_PINCH_MIN_M = 0.03
HARD_NEGATIVE_RANGE_M = (0.015, 0.03)

_TIP_SCALE_M = 0.001  # residual unit for tip distances
_PAD_WEIGHT = 3.0  # pads facing each other: a tie-breaker, not a constraint
_PRIOR_WEIGHT = 0.3  # per radian: stay near the relaxed start
_MAX_ATTEMPTS = 8


def thumb_finger_distances(keypoints: np.ndarray) -> np.ndarray:
    """True distances (..., 4) from the thumb tip to the index, middle, ring and pinky tips."""
    tips = np.asarray(keypoints)[..., MEDIAPIPE_TIPS, :]
    return np.linalg.norm(tips[..., 1:, :] - tips[..., :1, :], axis=-1)


def pinch_labels(keypoints: np.ndarray, threshold_m: float = CONTACT_DISTANCE_M) -> np.ndarray:
    """Thumb-finger contact per pair (..., 4) from true keypoints (..., 21, 3)."""
    return thumb_finger_distances(keypoints) < threshold_m


def batched_least_squares(
    fun: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    iterations: int = 40,
) -> np.ndarray:
    """Minimise |r(x)|² within bounds for many small independent problems at once; `fun(x (n, p))`
    returns residuals (n, m) and their Jacobian (n, m, p). Projected Levenberg-Marquardt with
    per-problem damping: variables held at a bound by the gradient sit out the step. (scipy's
    least_squares has no batched mode: one sparse problem over all rows took 0.27 s per pose.)"""
    x = np.clip(np.asarray(x0, dtype=np.float64), lower, upper)
    p = x.shape[1]
    r, jac = fun(x)
    cost = (r**2).sum(axis=1)
    damping = np.full(len(x), 1e-3)
    for _ in range(iterations):
        grad = np.einsum("nmp,nm->np", jac, r)
        held = ((x <= lower) & (grad > 0)) | ((x >= upper) & (grad < 0))
        free = np.where(held[:, None, :], 0.0, jac)
        jtj = np.swapaxes(free, 1, 2) @ free
        lhs = jtj + damping[:, None, None] * (np.eye(p) + jtj * np.eye(p))
        step = np.linalg.solve(lhs, -np.where(held, 0.0, grad)[..., None])[..., 0]
        x_new = np.clip(x + step, lower, upper)
        r_new, jac_new = fun(x_new)
        cost_new = (r_new**2).sum(axis=1)
        better = cost_new < cost
        x[better], r[better], jac[better] = x_new[better], r_new[better], jac_new[better]
        cost[better] = cost_new[better]
        damping = np.clip(np.where(better, damping / 3.0, damping * 4.0), 1e-9, 1e9)
    return x


def _reach(op: SimulatedOperator, q0: np.ndarray, finger: np.ndarray, distance: np.ndarray) -> np.ndarray:
    """Poses near `q0` (n, 5, 4) whose thumb tip is `distance` (n,) from `finger`'s tip (n,, 1..4),
    moving only the thumb's four joints and the finger's abduction, MCP and PIP (its DIP follows PIP at
    the operator's ratio); distance 0 means touching."""
    n = len(q0)
    rows = np.arange(n)
    sk, ratio = op.skeleton, op.dip_pip_ratio
    f_lower, f_upper = sk.lower[finger, :3], sk.upper[finger, :3].copy()
    f_upper[:, 2] = np.minimum(f_upper[:, 2], sk.upper[finger, 3] / ratio)  # DIP must stay in range too
    lower = np.concatenate([np.broadcast_to(sk.lower[0], (n, 4)), f_lower], axis=1)
    upper = np.concatenate([np.broadcast_to(sk.upper[0], (n, 4)), f_upper], axis=1)
    x0 = np.clip(np.concatenate([q0[:, 0], q0[rows, finger, :3]], axis=1), lower, upper)
    touch = distance <= 0
    # d(joint angles of thumb and finger, 8) / d(variables, 7): identity, and DIP = ratio * PIP.
    chain_rule = np.zeros((8, 7))
    chain_rule[np.arange(7), np.arange(7)] = 1.0
    chain_rule[7, 6] = ratio

    def pose(x: np.ndarray) -> np.ndarray:
        q = q0.copy()
        q[:, 0] = x[:, :4]
        q[rows, finger] = np.concatenate([x[:, 4:], ratio * x[:, 6:]], axis=1)
        return q

    def fun(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        c = sk.chain(pose(x))
        tips = c.keypoints[:, MEDIAPIPE_TIPS]
        digits = np.stack([np.zeros_like(finger), finger], axis=1)  # (n, 2): thumb, finger
        axes = c.joint_axes[rows[:, None], digits].reshape(n, 8, 3)
        lever = tips[rows[:, None], digits][:, :, None] - c.joint_origins[rows[:, None], digits]
        sign = np.repeat([1.0, -1.0], 4)[:, None]  # the gap is thumb tip minus finger tip
        d_gap = sign * np.cross(axes, lever.reshape(n, 8, 3))  # (n, 8 joints, 3)
        gap = tips[:, 0] - tips[rows, finger]
        norm = np.linalg.norm(gap, axis=-1, keepdims=True)
        along = gap / np.maximum(norm, 1e-12)
        r_tip = np.where(touch[:, None], gap, np.pad(norm - distance[:, None], ((0, 0), (0, 2))))
        j_tip = np.where(
            touch[:, None, None],
            np.swapaxes(d_gap, 1, 2),
            np.pad(np.einsum("nk,npk->np", along, d_gap)[:, None], ((0, 0), (0, 2), (0, 0))),
        )
        pad_t, pad_f = c.pads[:, 0], c.pads[rows, finger]
        other = np.repeat(np.stack([pad_f, pad_t], axis=1), 4, axis=1)  # (n, 8, 3)
        own = np.repeat(np.stack([pad_t, pad_f], axis=1), 4, axis=1)
        r_pad = _PAD_WEIGHT * (1.0 + np.einsum("nk,nk->n", pad_t, pad_f))
        j_pad = _PAD_WEIGHT * np.einsum("npk,npk->np", np.cross(axes, own), other)
        r = np.concatenate([r_tip / _TIP_SCALE_M, r_pad[:, None], _PRIOR_WEIGHT * (x - x0)], axis=1)
        jac = np.concatenate([j_tip / _TIP_SCALE_M, j_pad[:, None]], axis=1) @ chain_rule
        jac = np.concatenate([jac, np.broadcast_to(_PRIOR_WEIGHT * np.eye(7), (n, 7, 7))], axis=1)
        return r, jac

    return pose(batched_least_squares(fun, x0, lower, upper))


def _relaxed_start(op: SimulatedOperator, n: int, rng: np.random.Generator) -> np.ndarray:
    """A half-closed hand with the thumb lifted part-way across the palm: where pinches begin."""
    q = synergy_poses(op, n, rng, closure_range=(0.3, 0.6))
    q[:, 0] = op.skeleton.upper[0] * rng.uniform([0.2, 0.5, 0.2, 0.1], [0.6, 0.9, 0.5, 0.5], (n, 4))
    return q


def _solve_until(op: SimulatedOperator, n: int, rng: np.random.Generator, target, accept) -> np.ndarray:
    """Solve `_reach` toward `target(m) -> (finger, distance)` from fresh relaxed starts until
    `accept(keypoints, finger)` holds for `n` poses."""
    done: list[np.ndarray] = []
    for _ in range(_MAX_ATTEMPTS):
        need = n - sum(len(d) for d in done)
        if need == 0:
            break
        finger, distance = target(need)
        q = _reach(op, _relaxed_start(op, need, rng), finger, distance)
        done.append(q[accept(op.skeleton.forward(q), finger)])
    q = np.concatenate(done)
    if len(q) < n:
        raise RuntimeError(f"only {len(q)} of {n} poses reached their targets for operator {op.index}")
    return q


def pinch_poses(
    op: SimulatedOperator, n: int, rng: np.random.Generator, fingers: tuple[int, ...] = (1, 2, 3, 4)
) -> np.ndarray:
    """`n` poses (n, 5, 4), each touching the thumb tip to one finger tip drawn from `fingers` (1 = index);
    any other pair touches as well or stays at least 1.5 cm apart."""
    if n == 0:
        return np.zeros((0, 5, 4))

    def target(m):
        return rng.choice(np.asarray(fingers), m), np.zeros(m)

    def accept(keypoints, finger):
        d = thumb_finger_distances(keypoints)
        # Every other pair touches too or stays clear of the band a label could not call.
        unclear = ((d > TOUCH_TOLERANCE_M) & (d < HARD_NEGATIVE_RANGE_M[0])).any(axis=1)
        return (d[np.arange(len(finger)), finger - 1] <= TOUCH_TOLERANCE_M) & ~unclear

    return _solve_until(op, n, rng, target, accept)


# Kinds of motion inside a held pinch, and which digits each perturbs between keyframes (thumb, finger).
PINCH_MOTIONS: dict[str, tuple[bool, bool]] = {
    "roll": (True, True),  # both digits turn together: the contact point travels
    "slide": (True, True),
    "press": (False, False),  # the pair stays put and the contact tightens and loosens
    "finger": (False, True),  # one finger moves against a still thumb
    "thumb": (True, False),
}
PINCH_MOTION_GAP_M = (0.0, 0.006)  # true tip gap of a held pinch's keyframes: touching to lightly apart
_PINCH_MOTION_STEP_RAD = 0.3  # joint noise between keyframes of one held pinch (~1-3 cm of tip travel)


def pinch_motion_poses(
    op: SimulatedOperator, n_holds: int, keyframes_per_hold: int, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """`n_holds` held pinches of `keyframes_per_hold` keyframes each (n_holds * k, 5, 4), and the motion
    kind index (into `PINCH_MOTIONS`) of each hold (n_holds,).

    A hold keeps one thumb-finger pair within `PINCH_MOTION_GAP_M` while its digits move: each keyframe
    perturbs the previous one's joints of the digits its motion kind moves and re-solves the contact from
    there (the least-squares prior keeps the rest of the pose), so the pinch rolls, slides, presses or
    has one digit move against the other, as real pinches do (`notes/pinch-motion.md`).
    """
    kinds = list(PINCH_MOTIONS)
    if n_holds == 0:
        return np.zeros((0, 5, 4)), np.zeros(0, dtype=int)
    kind = rng.integers(0, len(kinds), n_holds)
    finger = rng.choice(np.array([1, 2, 3]), n_holds, p=[0.6, 0.28, 0.12])  # real pinch frequencies
    moves = np.array([PINCH_MOTIONS[kinds[k]] for k in kind], dtype=float)  # (n, 2)
    q = pinch_poses_of(op, _relaxed_start(op, n_holds, rng), finger, rng)
    frames = [q]
    rows = np.arange(n_holds)
    for _ in range(1, keyframes_per_hold):
        start = q.copy()
        noise = rng.normal(0.0, _PINCH_MOTION_STEP_RAD, (n_holds, 2, 4))
        start[:, 0] += moves[:, :1] * noise[:, 0]
        start[rows, finger] += moves[:, 1:] * noise[:, 1]
        q = pinch_poses_of(op, op.skeleton.clip(start), finger, rng)
        frames.append(q)
    return np.stack(frames, axis=1).reshape(-1, 5, 4), kind


def pinch_poses_of(
    op: SimulatedOperator, start: np.ndarray, finger: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """Poses near `start` (n, 5, 4) with the thumb tip a random `PINCH_MOTION_GAP_M` gap from `finger`'s tip."""
    return _reach(op, start, finger, rng.uniform(*PINCH_MOTION_GAP_M, len(start)))


def hard_negative_poses(op: SimulatedOperator, n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` poses with one finger tip 1.5-3 cm from the thumb tip and every pair at least 1.5 cm apart."""
    if n == 0:
        return np.zeros((0, 5, 4))
    low, high = HARD_NEGATIVE_RANGE_M

    def target(m):
        return rng.integers(1, 5, m), rng.uniform(low, high, m)

    def accept(keypoints, finger):
        d = thumb_finger_distances(keypoints)
        near = d[np.arange(len(finger)), finger - 1]
        return (d.min(axis=1) >= low) & (near <= high)

    return _solve_until(op, n, rng, target, accept)


def far_poses(op: SimulatedOperator, n: int, rng: np.random.Generator) -> np.ndarray:
    """`n` poses from the usual samplers with every thumb-finger pair more than 3 cm apart."""
    found: list[np.ndarray] = [np.zeros((0, 5, 4))]
    while sum(len(f) for f in found) < n:
        m = max(n, 16)
        q = np.concatenate([synergy_poses(op, m, rng), exploration_poses(op, m, rng), uniform_poses(op, m, rng)])
        keep = thumb_finger_distances(op.skeleton.forward(q)).min(axis=1) > NON_PINCH_MIN_M
        found.append(q[keep])
    q = np.concatenate(found)
    return q[rng.permutation(len(q))[:n]]


def pinch_set(
    op: SimulatedOperator,
    n: int,
    rng: np.random.Generator,
    positive_fraction: float = 0.5,
    hard_fraction: float = 0.3,
) -> tuple[np.ndarray, np.ndarray]:
    """A shuffled labelled set: joints (n, 5, 4) and true contact labels (n, 4); `positive_fraction`
    of the poses are pinches and `hard_fraction` of the rest hard negatives."""
    if not (0 <= positive_fraction <= 1 and 0 <= hard_fraction <= 1):
        raise ValueError("positive_fraction and hard_fraction must lie in [0, 1]")
    n_pos = round(n * positive_fraction)
    n_hard = round((n - n_pos) * hard_fraction)
    q = np.concatenate(
        [
            pinch_poses(op, n_pos, rng),
            hard_negative_poses(op, n_hard, rng),
            far_poses(op, n - n_pos - n_hard, rng),
        ]
    )
    q = q[rng.permutation(n)]
    return q, pinch_labels(op.skeleton.forward(q))
