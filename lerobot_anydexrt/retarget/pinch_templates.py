"""Robot pinch templates: configurations with the thumb tip touching another fingertip, per thumb-finger pair.

Why templates: glove data often misses the contact of a pinch (the paper's Fig. "sensor failure"), so a
mapped pinch lands a centimetre or more apart. When the contact classifier f_c says a pair pinches
(score > 0.5), the runtime replaces that pair's joints by the template whose thumb and finger tips are
nearest to the mapped ones (paper, appendix "Inference"), blended with its next nearest templates as the
solver blends its samples (`solver.blend_joints`).

How they are generated, from the solver's own per-finger tables, in two parts:
- dense: every finger sample whose nearest thumb sample is within `accept_m` already is a pinch (the
  tables compose exactly), one per `dense_voxel_m` cell of the contact point. Dense templates keep the
  snap responsive: a small motion of the mapped tips picks a nearby template. With only the sparse part
  below, snapping on a third of the test frames cost Wuji 9 points of end-to-end LMC.
- refined: the closest thumb-finger sample pairs, one per `voxel_m` cell of their midpoint (so templates
  cover the whole reachable pinch region), seed a few damped Gauss-Newton steps that close the gap on
  the pair's own joints, clipped to the range of the sample table (human-like: no hyperextension).
  This is what fingers with one DoF (Inspire, Ability) rely on: their tables almost never meet.
Templates whose final gap exceeds `accept_m` are dropped; a pair that cannot touch (an Inspire thumb
and ring finger) keeps its closest approaches instead (gap within `accept_m` of the smallest one), which
is the tightest pinch that hand can make. A pair with no thumb sample within 4 cm gets no template and
never snaps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pykdtree.kdtree import KDTree
from scipy.spatial import cKDTree

from lerobot_anydexrt.retarget.solver import FingerSolver, SolverHand, blend_joints, frame_axes

_FD_STEP = 1e-4
# Farthest apart (metres) a thumb and a finger sample may be to seed a template.
_SEED_RADIUS_M = 0.04


@dataclass(frozen=True)
class PairTemplates:
    """Templates of one thumb-finger pair: joints (T, Jt + Jf) on `joints`, tips (T, 6) = thumb tip, finger tip."""

    finger: int
    joints: np.ndarray
    q: np.ndarray
    tips: np.ndarray

    def __post_init__(self) -> None:
        # pykdtree: a fraction of scipy cKDTree's cost per single-frame query (docs/decisions.md, "Solver").
        object.__setattr__(self, "_tree", KDTree(np.ascontiguousarray(self.tips)) if len(self.tips) else None)

    def nearest(self, keys: np.ndarray, k: int = 1) -> tuple[np.ndarray, np.ndarray]:
        """Squared distances and rows (n, k) of the `k` templates nearest to keys (n, 6) (mapped thumb, finger)."""
        k = min(k, len(self.q))
        dist, rows = self._tree.query(np.ascontiguousarray(keys, dtype=np.float64), k=k, sqr_dists=True)
        return dist.reshape(len(keys), k), rows.astype(np.intp).reshape(len(keys), k)


def _close_gaps(solver: FingerSolver, q: np.ndarray, finger: np.ndarray, movable: np.ndarray, steps: int) -> np.ndarray:
    """Damped Gauss-Newton minimising |thumb tip - finger tip|^2, all pairs at once.

    q (N, D) seeds, finger (N,) the pair's finger per row, movable (N, D) the joints each row may change.
    Finite differences over all D joints keep it one FK call per step (a pytorch-kinematics call costs
    far more in overhead than in rows); joints a row may not move get a zero Jacobian column, which the
    damping turns into a zero step.
    """
    n, d = q.shape
    probe = np.concatenate([np.zeros((1, d)), np.eye(d) * _FD_STEP])  # (D + 1, D)
    rows = np.arange(n)
    for _ in range(steps):
        tips = np.asarray(solver.hand.fingertips((q[:, None] + probe).reshape(-1, d)), dtype=np.float64)
        tips = tips.reshape(n, d + 1, -1, 3)
        gap = tips[:, :, 0] - tips[rows, :, finger]  # (N, D + 1, 3)
        jac = ((gap[:, 1:] - gap[:, :1]) / _FD_STEP) * movable[..., None]  # (N, D, 3)
        lhs = jac @ jac.transpose(0, 2, 1) + 1e-5 * np.eye(d)
        q = np.clip(q - np.linalg.solve(lhs, jac @ gap[:, 0, :, None])[..., 0], solver.q_low, solver.q_high)
    return q


def _close_pairs(
    solver: FingerSolver, finger: int, radius_m: float, voxel_m: float, limit: int | None = None
) -> np.ndarray:
    """Configurations (n, D) pairing finger samples with their nearest thumb sample within `radius_m`:
    the closest pair per `voxel_m` cell of the pair's midpoint, closest cells first, at most `limit`."""
    thumb_rows, thumb_tips = solver.finger_table(0)
    finger_rows, finger_tips = solver.finger_table(finger)
    dist, nearest = cKDTree(thumb_tips).query(finger_tips, distance_upper_bound=radius_m)
    close = np.flatnonzero(np.isfinite(dist))
    close = close[np.argsort(dist[close], kind="stable")]
    middle = (finger_tips[close] + thumb_tips[nearest[close]]) / 2
    _, first = np.unique(np.floor(middle / voxel_m).astype(np.int64), axis=0, return_index=True)
    chosen = close[np.sort(first)][:limit]
    rows = np.tile(np.array([solver.finger_table(f)[0][0] for f in range(solver.n_fingers)]), (len(chosen), 1))
    rows[:, 0] = thumb_rows[nearest[chosen]]
    rows[:, finger] = finger_rows[chosen]
    return solver.table_index_q(rows)


@dataclass(frozen=True)
class PinchTemplates:
    """Templates for every thumb-finger pair of a hand, in finger order (pair p is thumb with finger p + 1)."""

    pairs: tuple[PairTemplates, ...]

    @classmethod
    def build(
        cls,
        solver: FingerSolver,
        n_seeds: int = 128,
        voxel_m: float = 0.005,
        accept_m: float = 0.002,
        steps: int = 8,
        dense_voxel_m: float = 0.0015,
    ) -> PinchTemplates:
        """Templates for every pair from the solver's tables, not its reach samples (a pinch beyond the human-like
        poses turns the fingertips more; seconds: one FK call per refinement step)."""
        joints = [np.concatenate([solver.own[0], solver.own[f]]) for f in range(1, solver.n_fingers)]
        seeds = [_close_pairs(solver, f, _SEED_RADIUS_M, voxel_m, n_seeds) for f in range(1, solver.n_fingers)]
        finger = np.concatenate([np.full(len(s), f) for f, s in enumerate(seeds, start=1)])
        movable = np.zeros((len(finger), solver.neutral.shape[0]))
        for f, cols in enumerate(joints, start=1):
            movable[np.ix_(finger == f, cols)] = 1.0
        q = np.concatenate(seeds)
        if len(q):
            q = _close_gaps(solver, q, finger, movable, steps)
        dense = [_close_pairs(solver, f, accept_m, dense_voxel_m) for f in range(1, solver.n_fingers)]
        q = np.concatenate([q, *dense])
        finger = np.concatenate([finger, *(np.full(len(d), f) for f, d in enumerate(dense, start=1))])
        tips = np.asarray(solver.hand.fingertips(q), dtype=np.float64) if len(q) else np.zeros((0, solver.n_fingers, 3))
        gap = np.linalg.norm(tips[:, 0] - tips[np.arange(len(q)), finger], axis=-1)
        pairs = []
        for f, cols in enumerate(joints, start=1):
            mine = finger == f
            closest = gap[mine].min() if mine.any() else np.inf
            keep = mine & (gap <= max(accept_m, closest + accept_m))
            pairs.append(
                PairTemplates(f, cols, q[keep][:, cols], np.concatenate([tips[keep, 0], tips[keep, f]], axis=-1))
            )
        return cls(tuple(pairs))

    def snap_one(
        self, q: np.ndarray, mapped: np.ndarray, scores: np.ndarray, solver: FingerSolver, threshold: float = 0.5
    ) -> np.ndarray:
        """One frame's joints (D,) with its pinching pairs (score > threshold) closed onto the thumb.

        mapped (F, 3) are the mapper's targets, scores (F - 1,) the classifier's. The most confident pair
        takes its nearest templates' joints (thumb and finger), blended as the solver blends its samples
        (`solver.blend_joints`, the solver's `blend` and gate: one template alone steps between templates
        as the hand moves); the thumb can follow only one pair, so every other pinching pair (a tripod
        pinch) moves just its finger, to the solver's sample nearest the nearest template's thumb tip.
        Without this second step a thumb touching two fingers reproduced one contact of the two (Wuji,
        held-out operator: 81 of 121 missed contacts).
        """
        best = int(np.argmax(scores))
        pair = self.pairs[best]
        if not scores[best] > threshold or len(pair.q) == 0:
            return q
        q = q.copy()
        dist, rows = pair.nearest(np.concatenate([mapped[0], mapped[pair.finger]])[None], solver.config.blend)
        q[pair.joints] = blend_joints(dist[0], pair.q[rows[0]], solver.config.blend_gate_rad)
        thumb_tip = pair.tips[rows[0, 0], :3][None]
        for p in np.flatnonzero(np.asarray(scores) > threshold):
            if p != best:
                finger = self.pairs[p].finger
                q[solver.own[finger]] = solver.nearest_finger_joints(finger, thumb_tip)[0]
        return q

    def snap(
        self, q: np.ndarray, mapped: np.ndarray, scores: np.ndarray, solver: FingerSolver, threshold: float = 0.5
    ) -> np.ndarray:
        """`snap_one` on every row of q (N, D), mapped (N, F, 3) and scores (N, F - 1)."""
        q = q.copy()
        for i in np.flatnonzero((scores > threshold).any(-1)):
            q[i] = self.snap_one(q[i], mapped[i], scores[i], solver, threshold)
        return q

    def counts(self) -> list[int]:
        return [len(p.q) for p in self.pairs]

    def axes(self, hand: SolverHand, neutral: np.ndarray) -> list[np.ndarray]:
        """Per pair, its templates' thumb and finger tip-frame axes (T, 12) (`solver.frame_axes` of each), the
        other joints at `neutral` (one FK call)."""
        q = np.concatenate([np.tile(neutral, (len(p.q), 1)) for p in self.pairs])
        start = np.cumsum([0] + self.counts())
        for pair, a, b in zip(self.pairs, start[:-1], start[1:]):
            q[a:b, pair.joints] = pair.q
        frames = (
            np.asarray(hand.forward(q)[1], dtype=np.float64) if len(q) else np.zeros((0, len(self.pairs) + 1, 3, 3))
        )
        return [
            np.concatenate([frame_axes(frames[a:b, 0]), frame_axes(frames[a:b, pair.finger])], axis=-1)
            for pair, a, b in zip(self.pairs, start[:-1], start[1:])
        ]

    def to_tensors(self) -> dict[str, np.ndarray]:
        """Arrays for the artifact's safetensors file."""
        out: dict[str, np.ndarray] = {}
        for pair in self.pairs:
            out[f"pinch.{pair.finger}.joints"] = pair.joints.astype(np.int64)
            out[f"pinch.{pair.finger}.q"] = pair.q
            out[f"pinch.{pair.finger}.tips"] = pair.tips
        return out

    @classmethod
    def from_tensors(cls, tensors: dict[str, np.ndarray], n_fingers: int) -> PinchTemplates:
        return cls(
            tuple(
                PairTemplates(
                    f,
                    np.asarray(tensors[f"pinch.{f}.joints"], dtype=int),
                    np.asarray(tensors[f"pinch.{f}.q"], dtype=np.float64),
                    np.asarray(tensors[f"pinch.{f}.tips"], dtype=np.float64),
                )
                for f in range(1, n_fingers)
            )
        )
