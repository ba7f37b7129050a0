"""The paper's few-shot anchors (appendix D), human side: the poses an operator performs and P2.

Two anchor types per digit, K0 = 5 poses each, performed with a few degrees of error:
- `lateral`: the digit's lateral joint swept across its range, flexions zero, the other digits flat (a
  hand on a table). Fingers: MCP abduction; thumb: CMC flexion in the palm plane.
- `bending`: abduction zero, beta1 = beta2 = lambda * beta3 (MCP, PIP, DIP; lambda = 2), beta1 from 0 to
  pi/2 in equal steps (pi/8 for K0 = 5). The thumb has no such rule: the operator imitates poses along a
  thumb bending trajectory, straight beside the index (t = 0) to curled into the palm (t = 1).

Pairing with the robot, by the trajectory parameter t in [0, 1] stored with every pose:
- lateral: t = 0 is the end of the sweep nearest the little finger (smallest y), t = 1 nearest the thumb;
- finger bending: t = beta1 / (pi/2);
- thumb bending: t is the fraction along the bending trajectory.
The robot side (P3) evaluates its own matching trajectory of the same type at the same t (its
lateral joint from the -y end to the +y end; its bending joints from straight to bent, the thumb along its
own bending trajectory), which gives the paired robot anchors; `interpolated` (P2) adds the in-between
points by linear interpolation between neighbouring anchors. A 4-finger robot uses digits 0-3.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.interpolate import interp1d
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.frames import MEDIAPIPE_TIPS
from lerobot_anydexrt.human.data import read_npz, write_npz
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.skeleton import N_DIGIT_JOINTS, N_DIGITS

ANCHOR_TYPES: tuple[str, ...] = ("lateral", "bending")
K0 = 5
INTERPOLATED_K: dict[str, int] = {"lateral": 50, "bending": 100}
BENDING_LAMBDA = 2.0
PERFORMANCE_ERROR_DEG = 3.0
# End of the human thumb's bending trajectory, as fractions of its upper limits (CMC flexion, CMC
# abduction, MP, IP): the thumb curled across the palm.
THUMB_BENT = np.array([0.7, 0.3, 0.9, 0.9])

_PARTS = ("hand_tips", "t")  # per type in a file: `<type>_hand_tips`, `<type>_t`
Measure = Callable[[np.ndarray], np.ndarray]  # joints (N, 5, 4) -> keypoints (N, 21, 3)


@dataclass(frozen=True, eq=False)
class AnchorSet:
    """Human anchors per type: `hand_tips[type] (5, K, 5, 3)` - for anchored digit i and pose j, all five
    fingertips (metres, wrist frame) - and `t[type] (5, K)`, each pose's place along the matching robot
    trajectory (see the module docstring)."""

    hand_tips: dict[str, np.ndarray]
    t: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _check(self.hand_tips, self.t, self.meta.get("source", "the anchor set"))

    def tips(self, kind: str) -> np.ndarray:
        """Each anchored digit's own tip (5, K, 3)."""
        tips = self.hand_tips[kind]
        return tips[np.arange(N_DIGITS), :, np.arange(N_DIGITS)]

    def interpolated(self, k: dict[str, int] | None = None) -> AnchorSet:
        """P2: `k[type]` anchors per digit (default 50 lateral, 100 bending), evenly spaced in t from the
        first to the last anchor, linearly interpolated between neighbouring anchors."""
        k = INTERPOLATED_K if k is None else k
        hand_tips, ts = {}, {}
        for kind in ANCHOR_TYPES:
            new_t = np.empty((N_DIGITS, k[kind]))
            new_tips = np.empty((N_DIGITS, k[kind], N_DIGITS, 3))
            for digit in range(N_DIGITS):
                t = self.t[kind][digit]
                order = np.argsort(t)
                new_t[digit] = np.linspace(t[order[0]], t[order[-1]], k[kind])
                new_tips[digit] = interp1d(t[order], self.hand_tips[kind][digit, order], axis=0)(new_t[digit])
            hand_tips[kind], ts[kind] = new_tips, new_t
        return AnchorSet(hand_tips, ts, {**self.meta, "interpolated": dict(k)})

    def rotated(self, rotation: Rotation) -> AnchorSet:
        """The anchors seen in a wrist frame rotated by `rotation` (as `data.rotate` does to samples)."""
        matrix = rotation.as_matrix()
        return AnchorSet({k: v @ matrix.T for k, v in self.hand_tips.items()}, dict(self.t), dict(self.meta))


def _check(hand_tips: dict[str, np.ndarray], t: dict[str, np.ndarray], source: str) -> None:
    for kind in ANCHOR_TYPES:
        if kind not in hand_tips or kind not in t:
            raise HumanDataError(f"{source} has no `{kind}` anchors; write both types with save_anchors.")
        tips, tk = np.asarray(hand_tips[kind]), np.asarray(t[kind])
        if tips.ndim != 4 or tips.shape[0] != N_DIGITS or tips.shape[2:] != (N_DIGITS, 3) or tips.shape[1] < 2:
            raise HumanDataError(
                f"`{kind}_hand_tips` in {source} has shape {tips.shape}; it must be (5, K >= 2, 5, 3)."
            )
        if tk.shape != tips.shape[:2]:
            raise HumanDataError(f"`{kind}_t` in {source} has shape {tk.shape}; it must be {tips.shape[:2]}.")
        if not (np.isfinite(tips).all() and np.isfinite(tk).all()):
            raise HumanDataError(f"`{kind}` anchors in {source} contain NaN or infinite values; record them again.")
        if np.abs(tips).max() > 0.5:
            raise HumanDataError(
                f"`{kind}_hand_tips` in {source} reach {np.abs(tips).max():.3g} from the wrist; convert them to metres."
            )
        if tk.min() < 0 or tk.max() > 1 or (np.diff(np.sort(tk, axis=1), axis=1) <= 0).any():
            raise HumanDataError(f"`{kind}_t` in {source} must be distinct values in [0, 1] per digit.")


def anchor_poses(
    op: SimulatedOperator,
    kind: str,
    rng: np.random.Generator,
    k0: int = K0,
    error_deg: float = PERFORMANCE_ERROR_DEG,
    bending_lambda: float = BENDING_LAMBDA,
) -> tuple[np.ndarray, np.ndarray]:
    """The poses the operator performs for anchors of `kind`: joints (5, k0, 5, 4) per anchored digit and
    their t (5, k0)."""
    sk = op.skeleton
    s = np.linspace(0.0, 1.0, k0)
    target = np.zeros((N_DIGITS, k0, N_DIGITS, N_DIGIT_JOINTS))
    own = target[np.arange(N_DIGITS), :, np.arange(N_DIGITS)]  # (5, k0, 4): each digit's own joints
    if kind == "lateral":
        own[..., 0] = sk.lower[:, None, 0] + s * (sk.upper[:, None, 0] - sk.lower[:, None, 0])
    elif kind == "bending":
        beta1 = s * np.pi / 2
        own[1:, :, 1:] = np.stack([beta1, beta1, beta1 / bending_lambda], axis=-1)
        own[0] = s[:, None] * THUMB_BENT * sk.upper[0]
    else:
        raise ValueError(f"unknown anchor type {kind!r}; use one of {ANCHOR_TYPES}")
    target[np.arange(N_DIGITS), :, np.arange(N_DIGITS)] = own
    t = np.broadcast_to(s, (N_DIGITS, k0)).copy()
    if kind == "lateral":  # t grows toward +y whichever way the joint turns
        ends = sk.forward(target[:, [0, -1]])[..., MEDIAPIPE_TIPS, 1]  # (5, 2, 5): tip y
        toward_ulnar = (
            ends[np.arange(N_DIGITS), 1, np.arange(N_DIGITS)] < ends[np.arange(N_DIGITS), 0, np.arange(N_DIGITS)]
        )
        t[toward_ulnar] = 1.0 - t[toward_ulnar]
    performed = sk.clip(target + np.deg2rad(rng.normal(0.0, error_deg, target.shape)))
    return performed, t


def human_anchors(
    op: SimulatedOperator,
    rng: np.random.Generator,
    measure: Measure | None = None,
    k0: int = K0,
    error_deg: float = PERFORMANCE_ERROR_DEG,
    bending_lambda: float = BENDING_LAMBDA,
) -> AnchorSet:
    """P1: the operator performs both anchor types; `measure` turns joints into keypoints (a glove's
    `keypoints`; default the true hand)."""
    measure = op.skeleton.forward if measure is None else measure
    hand_tips, ts = {}, {}
    for kind in ANCHOR_TYPES:
        q, t = anchor_poses(op, kind, rng, k0, error_deg, bending_lambda)
        keypoints = measure(q.reshape(-1, N_DIGITS, N_DIGIT_JOINTS))
        hand_tips[kind] = keypoints[:, MEDIAPIPE_TIPS].reshape(N_DIGITS, k0, N_DIGITS, 3)
        ts[kind] = t
    meta = {**op.describe(), "k0": k0, "error_deg": error_deg, "bending_lambda": bending_lambda}
    return AnchorSet(hand_tips, ts, meta)


def save_anchors(path: str | Path, anchors: AnchorSet) -> Path:
    """Write `anchors` as `.npz`: `<type>_hand_tips`, `<type>_t`, `meta` (JSON)."""
    arrays = {f"{k}_{part}": getattr(anchors, part)[k] for k in ANCHOR_TYPES for part in _PARTS}
    return write_npz(path, arrays, anchors.meta, "anchors")


def load_anchors(path: str | Path) -> AnchorSet:
    """Anchors written by `save_anchors`; a `HumanDataError` names what is wrong with the file."""
    path = Path(path)
    keys = tuple(f"{k}_{part}" for k in ANCHOR_TYPES for part in _PARTS)
    arrays, meta = read_npz(path, (*keys, "meta"), "anchors")
    missing = [k for k in keys if k not in arrays]
    if missing:
        raise HumanDataError(f"{path} lacks {missing}; it is not an anchor file (write one with save_anchors).")
    parts = {part: {k: arrays[f"{k}_{part}"].astype(np.float64) for k in ANCHOR_TYPES} for part in _PARTS}
    return AnchorSet(**parts, meta={**meta, "source": str(path)})
