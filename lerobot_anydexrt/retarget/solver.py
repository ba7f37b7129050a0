"""Solver f_s: robot joints from retargeted fingertips by nearest-neighbour search, one search per finger.

Each finger's tip depends only on its own joints, so each finger searches its own table (the fingertips of
a human-like sample table paired with that finger's joint values); a joint shared by several fingers is held
at the hand's neutral value so the per-finger answers compose into one configuration. All finger tables sit
in one kd-tree, each shifted along x by `FINGER_OFFSET_M`, so one query answers every finger; each table is
deduplicated on a voxel grid (`dedup_m`) because samples on a curve (one-DoF fingers) make queries slow.

A finger's joints are the inverse-distance-weighted mean of its `blend` nearest samples (continuous in the
target), leaving out neighbours more than `blend_gate_rad` away in joint space (another branch of the
reach); `blend = 1` is the paper's nearest sample. `continuity_m` (off) prefers, among near-equal samples,
the one closest to the previous solution; `ik_iters` (off) refines the sample by damped least squares within
the table's joint range. A `reach` table (the hand's whole URDF range, `SolverConfig.reach_sampler`) adds, per
finger, the samples whose tip lies more than `reach_margin_m` from every sample of the table: a target the
mapper puts beyond the human-like poses is still followed, and those within them solve as before. Why these
defaults: docs/decisions.md ("Solver").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
from pykdtree.kdtree import KDTree

from lerobot_anydexrt.errors import AnyDexRTError

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.tables import SampleTable

# Shift between stacked finger tables: fingertip workspaces are < 0.5 m, so no query can cross fingers
# (targets are clipped to 2 m around the hand first), and float32 keeps ~4 um resolution at 40 m.
FINGER_OFFSET_M = 10.0
_TARGET_LIMIT_M = 2.0
# A neighbour closer than this counts as this close (blending weights stay finite on an exact hit).
_MIN_BLEND_SQ_DIST = np.float32(1e-10)  # (10 um)^2
# Step of the finite differences the optional IK uses for its Jacobian (radians).
_FD_STEP = 1e-4


class SolverHand(Protocol):
    """What the solver needs of a hand model (`HandModel` satisfies it)."""

    fingers: tuple[str, ...]
    joint_names: list[str]
    finger_joints: dict[str, np.ndarray]

    def fingertips(self, q: np.ndarray) -> np.ndarray: ...

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...

    def neutral_q(self) -> np.ndarray: ...


@dataclass(frozen=True)
class SolverConfig:
    """Search settings (stored in the artifact manifest)."""

    candidates: int = 8
    continuity_m: float = 0.0
    blend: int = 4
    blend_gate_rad: float = 0.4
    dedup_m: float = 2.5e-4
    ik_iters: int = 0
    ik_damping: float = 1e-4
    reach_sampler: str | None = "uniform"  # samples beyond the table's reach (None: the table alone)
    reach_margin_m: float = 0.004  # how far beyond every table sample a reach sample's tip must lie

    def __post_init__(self) -> None:
        if self.blend < 1 or not self.blend_gate_rad > 0 or not self.reach_margin_m > 0:
            raise AnyDexRTError(
                f"The solver's blend must be at least 1 and its gate and reach margin positive, got {self.blend}, "
                f"{self.blend_gate_rad} and {self.reach_margin_m}."
            )
        if self.blend > 1 and self.continuity_m > 0:
            raise AnyDexRTError(
                "The solver's continuity picks one sample and blending averages several: set blend=1 to use "
                "continuity_m."
            )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> SolverConfig:
        """A manifest's settings; one written before blending existed keeps its continuity rule (blend 1)."""
        if "blend" not in data and data.get("continuity_m", 0.0) > 0:
            data = {**data, "blend": 1}
        return cls(**data)


def blend_joints(sq_dist: np.ndarray, joints: np.ndarray, gate_rad: float, weight_column: bool = False) -> np.ndarray:
    """Inverse-distance-weighted mean (..., W) of neighbours' joints (..., k, W) at squared distances (..., k),
    nearest first; neighbours more than `gate_rad` from the nearest one's joints (on any joint) weigh nothing.

    `weight_column`: the joints' last column is all ones (the solver's table carries one), so the one
    matmul also sums the weights (the result's last column stays 1). Few numpy calls on purpose: at one
    frame each costs more than its arithmetic (docs/bench-latency.md).
    """
    spread = joints - joints[..., :1, :]
    np.abs(spread, out=spread)
    weight = np.reciprocal(sq_dist + _MIN_BLEND_SQ_DIST)
    weight[spread.max(-1) > gate_rad] = 0.0
    if not weight_column:
        weight /= weight.sum(-1, keepdims=True)
    blended = np.matmul(weight[..., None, :], joints)[..., 0, :]
    return blended / blended[..., -1:] if weight_column else blended


def damped_step(system: np.ndarray, residual: np.ndarray, damping: np.ndarray) -> np.ndarray:
    """The damped least-squares step (n, J) of residuals (n, R) with Jacobians (n, R, J) and damping (J, J)."""
    lhs = system.transpose(0, 2, 1) @ system + damping
    return np.linalg.solve(lhs, system.transpose(0, 2, 1) @ residual[..., None])[..., 0]


def frame_axes(frames: np.ndarray) -> np.ndarray:
    """A tip frame's distal and bending axes, e1 then e3, as one vector (..., 6) from frames (..., 3, 3)."""
    return np.concatenate([frames[..., :, 0], frames[..., :, 2]], axis=-1)


def shared_joints(hand: SolverHand) -> np.ndarray:
    """Indices of actuated joints in the joint group of more than one finger (held at neutral)."""
    counts = np.zeros(len(hand.joint_names), dtype=int)
    for finger in hand.fingers:
        counts[np.asarray(hand.finger_joints[finger], dtype=int)] += 1
    return np.flatnonzero(counts > 1)


def own_joints(hand: SolverHand) -> list[np.ndarray]:
    """Per finger, the indices of the joints the solver sets for it (its group minus shared joints)."""
    shared = set(shared_joints(hand).tolist())
    return [
        np.array([j for j in np.asarray(hand.finger_joints[f], dtype=int) if j not in shared], dtype=int)
        for f in hand.fingers
    ]


def _dedup(tips: np.ndarray, resolution: float) -> np.ndarray:
    """Row indices keeping one sample per voxel of `resolution` metres (first occurrence, sorted)."""
    keys = np.floor(tips / resolution).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(first)


def _beyond(tips: np.ndarray, others: np.ndarray, margin: float) -> np.ndarray:
    """Row indices of `others` (M, 3) farther than `margin` metres from every point of `tips` (N, 3)."""
    dist, _ = KDTree(np.ascontiguousarray(tips, dtype=np.float64)).query(np.ascontiguousarray(others, np.float64))
    return np.flatnonzero(dist > margin)


class FingerSolver:
    """Per-finger nearest-neighbour search over a sample table, batched and single-frame.

    `table_q (M, D)` are joint samples of `hand` (a `SampleTable.q`); `table_tips (M, F, 3)` their tips;
    `table_frames (M, F, 3, 3)`, optional, their tip frames (`nearest_axes` needs them). `reach`, optional,
    is a table of the hand's whole range whose samples beyond this table's reach join each finger's search.
    """

    def __init__(
        self,
        hand: SolverHand,
        table_q: np.ndarray,
        table_tips: np.ndarray,
        config: SolverConfig | None = None,
        table_frames: np.ndarray | None = None,
        reach: SampleTable | None = None,
    ):
        self.hand = hand
        self.config = config or SolverConfig()
        self.neutral = np.asarray(hand.neutral_q(), dtype=np.float64).copy()
        self.shared = shared_joints(hand)
        q, tips, frames = self._table(table_q, table_tips, table_frames)
        extra = None if reach is None else self._table(reach.q, reach.tips, None if frames is None else reach.frames)
        self.q_low, self.q_high = q.min(axis=0), q.max(axis=0)
        if extra is not None:
            self.q_low, self.q_high = np.minimum(self.q_low, extra[0].min(0)), np.maximum(self.q_high, extra[0].max(0))
        self.own = own_joints(hand)
        n_fingers, n_joints = len(hand.fingers), len(hand.joint_names)
        # Each finger's joints padded to one width, plus a last column of ones: the blend's weight column.
        width = max(1, max(len(j) for j in self.own)) + 1

        stacked_tips, stacked_q, stacked_axes, counts, own_counts = [], [], [], [], []
        for f, joints in enumerate(self.own):
            sources = [(q, tips, frames, _dedup(tips[:, f], self.config.dedup_m))]
            if extra is not None:
                far = _beyond(tips[sources[0][3], f], extra[1][:, f], self.config.reach_margin_m)
                sources.append((*extra, far[_dedup(extra[1][far, f], self.config.dedup_m)]))
            for source_q, source_tips, source_frames, keep in sources:
                padded = np.zeros((len(keep), width))
                padded[:, : len(joints)] = source_q[keep][:, joints]
                padded[:, -1] = 1.0
                stacked_tips.append(source_tips[keep, f] + self._offset(f))
                stacked_q.append(padded)
                if source_frames is not None:
                    stacked_axes.append(frame_axes(source_frames[keep, f]))
            counts.append(sum(len(source[3]) for source in sources))
            own_counts.append(len(sources[0][3]))
        self.finger_sizes = np.array(counts)
        self._table_sizes = np.array(own_counts)  # each finger's block starts with the table's own samples
        # Each row's tip-frame axes (M', 6), when the table's frames were given (`nearest_axes`).
        self.table_axes = np.concatenate(stacked_axes).astype(np.float32) if stacked_axes else None
        # float32 (joints to ~1e-7 rad): half the memory a query and a gather walk through; the
        # single-frame path is cache-bound (docs/bench-latency.md).
        self.table_tips = np.concatenate(stacked_tips).astype(np.float32)  # (M', 3), fingers shifted
        self.table_joints = np.concatenate(stacked_q).astype(np.float32)  # (M', width): own joints, zero-padded, then 1
        self.tree = KDTree(self.table_tips)
        self.continuity = self.config.continuity_m > 0
        wanted = self.config.candidates if self.continuity else self.config.blend
        self.k = int(max(1, min(wanted, self.finger_sizes.min())))  # neighbours each query returns per finger
        # Scatter map: the actuated joint each (finger, slot) of a padded row sets; padding and weight slots
        # write to a scratch column D, so a configuration is one gather and one scatter into a (D + 1) row.
        self._slot_mask = np.zeros((n_fingers, width), dtype=bool)
        self._slot_joint = np.full((n_fingers, width), n_joints)
        for f, joints in enumerate(self.own):
            self._slot_mask[f, : len(joints)] = True
            self._slot_joint[f, : len(joints)] = joints
        self._slot_flat = self._slot_joint.ravel()  # the one-frame scatter (np.put: a third of fancy indexing)
        self._neutral_ext = np.append(self.neutral, 0.0)
        self._offsets = np.stack([self._offset(f) for f in range(n_fingers)]).astype(np.float32)  # (F, 3)
        # Targets are clamped to _TARGET_LIMIT_M around the hand after the shift (bounds in shifted space).
        self._low, self._high = self._offsets - _TARGET_LIMIT_M, self._offsets + _TARGET_LIMIT_M
        self._shifted = np.empty_like(self._offsets)  # solve_one's query buffer (one frame at a time)

    def _table(
        self, q: np.ndarray, tips: np.ndarray, frames: np.ndarray | None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """A table's joints, tips and frames checked against the hand, its shared joints held at neutral."""
        q = np.asarray(q, dtype=np.float64)
        tips = np.asarray(tips, dtype=np.float64)
        frames = None if frames is None else np.asarray(frames, dtype=np.float64)
        n_fingers, n_joints = len(self.hand.fingers), len(self.hand.joint_names)
        if (
            q.ndim != 2
            or q.shape[1] != n_joints
            or tips.shape != (len(q), n_fingers, 3)
            or len(q) == 0
            or (frames is not None and frames.shape != (len(q), n_fingers, 3, 3))
        ):
            raise AnyDexRTError(
                f"The solver table must hold (M, {n_joints}) joints, (M, {n_fingers}, 3) tips and, if given, "
                f"(M, {n_fingers}, 3, 3) frames for hand {getattr(self.hand, 'name', '?')}, got {q.shape}, "
                f"{tips.shape} and {None if frames is None else frames.shape}."
            )
        if self.shared.size and np.ptp(q[:, self.shared], axis=0).max() > 0:
            q = q.copy()
            q[:, self.shared] = self.neutral[self.shared]
            if frames is None:
                tips = np.asarray(self.hand.fingertips(q), dtype=np.float64)
            else:
                tips, frames = (np.asarray(a, dtype=np.float64) for a in self.hand.forward(q))
        return q, tips, frames

    @staticmethod
    def _offset(finger: int) -> np.ndarray:
        return np.array([finger * FINGER_OFFSET_M, 0.0, 0.0])

    @property
    def n_fingers(self) -> int:
        return len(self.own)

    def finger_table(self, finger: int) -> tuple[np.ndarray, np.ndarray]:
        """Stacked rows (M_f,) of one finger's deduplicated table, without the reach samples, and their tips
        (M_f, 3), unshifted."""
        start = int(self.finger_sizes[:finger].sum())
        rows = np.arange(start, start + int(self._table_sizes[finger]))
        return rows, self.table_tips[rows] - self._offsets[finger]

    def table_index_q(self, rows: np.ndarray) -> np.ndarray:
        """Full configurations (..., D) from stacked table rows (..., F), one row per finger."""
        return self._configurations(self.table_joints[rows])

    def joints_from_neighbours(self, sq_dist: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """Full configurations (..., D) from each finger's `k` nearest rows and their squared distances
        (..., F, k) (or (..., F) when k = 1): the blend of `blend_joints`, the nearest row alone when k = 1."""
        if self.k == 1:
            return self.table_index_q(rows)
        return self._configurations(
            blend_joints(sq_dist, self.table_joints[rows], self.config.blend_gate_rad, weight_column=True)
        )

    def _configurations(self, slots: np.ndarray) -> np.ndarray:
        """Full configurations (..., D) from per-finger padded joint values (..., F, W)."""
        if slots.ndim == 2:  # one frame (the runtime's hot path): a copy costs half of fill + broadcast
            out = self._neutral_ext.copy()
            np.put(out, self._slot_flat, slots)
            return out[:-1]
        out = np.empty(slots.shape[:-2] + self._neutral_ext.shape)
        out[...] = self._neutral_ext
        out[..., self._slot_joint] = slots
        return out[..., :-1]

    def _shift(self, targets: np.ndarray, fingers: Any, out: np.ndarray | None = None) -> np.ndarray:
        """float32 targets (..., n, 3) of `fingers` moved into the stacked tree's space and clamped there;
        three ufunc calls (np.clip costs as much as all three), the same arithmetic on every path."""
        shifted = np.add(targets, self._offsets[fingers], out=out)
        np.maximum(shifted, self._low[fingers], out=shifted)
        return np.minimum(shifted, self._high[fingers], out=shifted)

    def _query(self, targets: np.ndarray, fingers: Any, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Nearest `k` stacked rows of targets (..., n, 3) of `fingers` (n of them, or a slice): squared
        distances and rows shaped (..., n) or (..., n, k)."""
        shifted = self._shift(np.asarray(targets, dtype=np.float32), fingers)
        dist, rows = self.tree.query(np.ascontiguousarray(shifted.reshape(-1, 3)), k=k, sqr_dists=True)
        shape = shifted.shape[:-1] + ((k,) if k > 1 else ())
        return dist.reshape(shape), rows.astype(np.intp).reshape(shape)

    def nearest_axes(self, targets: np.ndarray) -> np.ndarray:
        """Tip-frame axes (N, F, 6) (`frame_axes`) of each finger's table sample nearest to targets (N, F, 3)."""
        if self.table_axes is None:
            raise AnyDexRTError("This solver was built without its table's frames, so it has no frame axes to give.")
        return self.table_axes[self._query(targets, slice(None), 1)[1]]

    def nearest_finger_joints(self, finger: int, points: np.ndarray) -> np.ndarray:
        """Values (n, J_f) of `finger`'s own joints at its samples nearest to tip positions (n, 3).

        Queries the tree directly (the pinch snap calls it per frame: `_query`'s generality costs 20 us)."""
        rows = self.tree.query(np.ascontiguousarray(self._shift(np.asarray(points, dtype=np.float32), finger)))[1]
        return self.table_joints[rows, : len(self.own[finger])]

    def continuous_rows(self, tips: np.ndarray, q_prev: np.ndarray | None = None) -> np.ndarray:
        """Stacked table rows (N, F) for targets (N, F, 3) under the continuity rule (the nearest rows when
        q_prev (N, D) is None)."""
        sq_dist, rows = self._query(tips, slice(None), self.k)
        if self.k == 1 or q_prev is None:
            return rows if self.k == 1 else rows[..., 0]
        prev = np.zeros(q_prev.shape[:-1] + self._slot_mask.shape)
        prev[..., self._slot_mask] = q_prev[..., self._slot_joint[self._slot_mask]]  # padding slots stay 0
        prev[..., -1] = 1.0  # the weight column
        jump = ((self.table_joints[rows] - prev[..., None, :]) ** 2).sum(-1)  # (N, F, k)
        dist = np.sqrt(sq_dist)
        allowed = dist <= dist[..., :1] + self.config.continuity_m
        pick = np.where(allowed, jump, np.inf).argmin(-1)
        return np.take_along_axis(rows, pick[..., None], -1)[..., 0]

    def solve(self, tips: np.ndarray, q_init: np.ndarray | None = None) -> np.ndarray:
        """Joints (N, D) for targets (N, F, 3); `q_init` (N, D) is the previous solution of each row."""
        tips = np.asarray(tips, dtype=np.float64)
        if tips.ndim != 3 or tips.shape[1:] != (self.n_fingers, 3):
            raise AnyDexRTError(f"Solver targets must have shape (N, {self.n_fingers}, 3), got {tips.shape}.")
        if q_init is not None:
            q_init = np.asarray(q_init, dtype=np.float64)
            if q_init.shape != (len(tips), len(self.neutral)):
                raise AnyDexRTError(f"q_init must have shape ({len(tips)}, {len(self.neutral)}), got {q_init.shape}.")
        if self.continuity:
            q = self.table_index_q(self.continuous_rows(tips, q_init))
        else:
            q = self.joints_from_neighbours(*self._query(tips, slice(None), self.k))
        if self.config.ik_iters > 0:
            q = self.refine(q, tips)
        return q

    def solve_one(self, tips: np.ndarray, q_prev: np.ndarray | None) -> np.ndarray:
        """Single frame: targets (F, 3) -> joints (D,); the runtime's hot path (no checks, no copies beyond
        need; not for concurrent use from several threads: the query buffer is shared)."""
        if not self.continuity:
            q = self.joints_from_neighbours(
                *self.tree.query(self._shift(tips, slice(None), self._shifted), k=self.k, sqr_dists=True)
            )
        else:
            q = self.table_index_q(self.continuous_rows(tips[None], None if q_prev is None else q_prev[None]))[0]
        return self.refine(q[None], tips[None])[0] if self.config.ik_iters > 0 else q

    def refine(self, q: np.ndarray, tips: np.ndarray) -> np.ndarray:
        """In place on q (N, D): `ik_iters` damped least-squares steps per finger on its own joints, towards targets
        (N, F, 3), with finite-difference Jacobians of the hand's FK."""
        n, d = q.shape
        eye = np.eye(d) * _FD_STEP
        for _ in range(self.config.ik_iters):
            probes = np.concatenate([q[:, None], q[:, None] + eye], axis=1).reshape(-1, d)
            fk = np.asarray(self.hand.fingertips(probes), dtype=np.float64).reshape(n, d + 1, self.n_fingers, 3)
            jac = ((fk[:, 1:] - fk[:, :1]) / _FD_STEP).transpose(0, 2, 3, 1)  # (N, F, 3, D)
            for f in range(self.n_fingers):
                self.own_step(q, jac[:, f], fk[:, 0, f] - tips[:, f], f)
        return q

    def own_step(
        self, q: np.ndarray, jac: np.ndarray, residual: np.ndarray, finger: int, scale: np.ndarray | None = None
    ) -> None:
        """In place on q (n, D): one damped least-squares step of `finger`'s own joints against its tip's residual
        (tip - goal, (n, 3)) with the tip's Jacobian (n, 3, D), times `scale` (n,) where given, those joints clipped
        to the table's range (the other joints are left as they are)."""
        joints = self.own[finger]
        if len(joints) == 0:
            return
        step = damped_step(jac[..., joints], residual, self.config.ik_damping * np.eye(len(joints)))
        if scale is not None:
            step = scale[:, None] * step
        q[:, joints] = np.clip(q[:, joints] - step, self.q_low[joints], self.q_high[joints])
