"""The mapper's training losses (paper §3.2–3.3) and the contact BCE (§3.4), finger-major tensors (F, B, ...).

Every term works in the normalised spaces of `normalization.py` and is averaged per finger, then over
fingers (equal batch sizes per finger make that one mean). Norms use `torch.linalg.norm`, whose gradient
is zero (not NaN) at a zero vector: resting-hand recordings hold many exact duplicate frames.

The nearest robot sample of a mapped point (for the Chamfer terms and for the robot frame of the motion
loss) comes from a `RobotIndex` (one kd-tree per finger, built once): the gradient of min_k ||f(x) - y_k||
only needs the index k, so no dense N x 100k distance matrix is ever formed.
"""

from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as nnf
from pykdtree.kdtree import KDTree
from scipy.spatial import cKDTree

from lerobot_anydexrt.errors import AnyDexRTError

# Robot samples closer than this (normalised units) are merged before indexing. A 1-DoF finger puts
# 100k samples on a curve, and kd-tree queries from off such a curve are far slower; volumes
# (multi-DoF fingers) are far sparser than this and keep nearly every sample.
DEDUP_VOXEL = 2e-3
# Directions of displacements shorter than this (normalised units) are treated as zero.
_DIR_EPS = 1e-9


def _dedup(points: np.ndarray, voxel: float) -> np.ndarray:
    """Indices (sorted) of one sample per occupied voxel of size `voxel`."""
    cells = np.floor(points / voxel).astype(np.int64)
    cells -= cells.min(axis=0)
    keys = np.ravel_multi_index(cells.T, cells.max(axis=0) + 1)  # one integer per voxel: a fast 1-D unique
    _, first = np.unique(keys, return_index=True)
    return np.sort(first)


class RobotIndex:
    """Per-finger spatial index over robot fingertip samples (normalised) with their local frames."""

    def __init__(self, points: np.ndarray, frames: np.ndarray, voxel: float = DEDUP_VOXEL) -> None:
        points = np.asarray(points, dtype=np.float64)
        frames = np.asarray(frames, dtype=np.float32)
        if points.ndim != 3 or points.shape[-1] != 3 or frames.shape != (*points.shape, 3):
            raise AnyDexRTError(
                f"Robot samples must be points (N, F, 3) with frames (N, F, 3, 3), got {points.shape} and "
                f"{frames.shape}."
            )
        self.n_fingers = points.shape[1]
        # pykdtree: the same exact nearest neighbours as scipy's cKDTree, faster (docs/decisions.md, "Solver").
        self.trees: list[KDTree] = []
        self.points: list[torch.Tensor] = []
        self.frames: list[torch.Tensor] = []
        for f in range(self.n_fingers):
            keep = _dedup(points[:, f], voxel)
            self.trees.append(KDTree(np.ascontiguousarray(points[keep, f])))
            self.points.append(torch.as_tensor(points[keep, f], dtype=torch.float32))
            self.frames.append(torch.as_tensor(frames[keep, f]))

    def to(self, device: torch.device | str) -> RobotIndex:
        self.points = [p.to(device) for p in self.points]
        self.frames = [r.to(device) for r in self.frames]
        return self

    def sizes(self) -> list[int]:
        """Samples kept per finger after deduplication."""
        return [len(p) for p in self.points]

    def query(self, y: torch.Tensor) -> list[np.ndarray]:
        """Index of the nearest sample for each point of y (F, B, 3), per finger."""
        arr = y.detach().to("cpu", torch.float64).numpy()
        return [self.trees[f].query(np.ascontiguousarray(arr[f]))[1].astype(np.int64) for f in range(self.n_fingers)]

    def nearest(self, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Nearest robot samples (F, B, 3) and their frames (F, B, 3, 3) for mapped points y (F, B, 3), no gradient."""
        idx = self.query(y)
        pos = torch.stack([self.points[f][torch.as_tensor(i, device=self.points[f].device)] for f, i in enumerate(idx)])
        rot = torch.stack([self.frames[f][torch.as_tensor(i, device=self.frames[f].device)] for f, i in enumerate(idx)])
        return pos.to(y.dtype), rot.to(y.dtype)


def partial_chamfer(mapped: torch.Tensor, nearest_robot: torch.Tensor) -> torch.Tensor:
    """One-way (human -> robot) Chamfer: mean distance from each mapped point to its nearest robot sample."""
    return torch.linalg.norm(mapped - nearest_robot.detach(), dim=-1).mean()


def reverse_chamfer(mapped: torch.Tensor, robot_batch: torch.Tensor) -> torch.Tensor:
    """Robot -> human half of a full two-way Chamfer (GeoRT): mean distance from each robot sample (F, R, 3)
    to its nearest mapped point (F, B, 3); the gradient reaches the mapped points that are chosen."""
    arr = mapped.detach().to("cpu", torch.float64).numpy()
    rob = robot_batch.detach().to("cpu", torch.float64).numpy()
    picked = []
    for f in range(mapped.shape[0]):
        idx = cKDTree(arr[f]).query(rob[f], workers=1)[1]
        picked.append(mapped[f, torch.as_tensor(idx, device=mapped.device)])
    return torch.linalg.norm(torch.stack(picked) - robot_batch, dim=-1).mean()


def distance_preservation(x: torch.Tensor, y: torch.Tensor, group: int = 64) -> torch.Tensor:
    """Pairwise distance preservation, mean over pairs j != p of (||y_j - y_p|| - ||x_j - x_p||)^2.

    x, y: (F, B, 3) human and mapped points whose rows are independent random draws. All B^2 pairs would
    dominate a training step, so the batch is cut into consecutive groups of `group` rows and all pairs
    inside each group are used (`group - 1` random partners per sample; docs/decisions.md). Broadcast
    differences rather than gathered partners keep the backward pass free of scatter-adds; the zero
    self-pairs are excluded from the mean and have zero (not NaN) gradient.
    """
    n_f, b, _ = x.shape
    group = max(2, min(group, b))
    rows = b - b % group

    def pair_dist(p: torch.Tensor) -> torch.Tensor:
        g = p[:, :rows].reshape(n_f, rows // group, group, 1, 3)
        return torch.linalg.norm(g - g.transpose(2, 3), dim=-1)

    sq = (pair_dist(y) - pair_dist(x)).square()
    return sq.sum() / (n_f * (rows // group) * group * (group - 1))


def to_local(frames: torch.Tensor, v: torch.Tensor) -> torch.Tensor:
    """Local coordinates R^T v of vectors v (..., 3) in frames (..., 3, 3) with columns (e1, e2, e3)."""
    return (frames * v[..., :, None]).sum(-2)


def local_motion(
    dx: torch.Tensor, dy: torch.Tensor, frames_human: torch.Tensor, frames_robot: torch.Tensor
) -> torch.Tensor:
    """Negative mean cosine between a human perturbation and the mapped response, each in its local frame.

    dx: human perturbations (F, B, 3); dy = f(x + dx) - f(x) (F, B, 3); frames_human: the human sample's
    fingertip frame; frames_robot: the frame of the mapped point's nearest robot sample (both (F, B, 3, 3)).
    A zero response contributes cosine 0.
    """
    u = nnf.normalize(to_local(frames_human, dx), dim=-1, eps=_DIR_EPS)
    w = nnf.normalize(to_local(frames_robot.detach(), dy), dim=-1, eps=_DIR_EPS)
    return -(u * w).sum(-1).mean()


def global_motion(dx: torch.Tensor, dy: torch.Tensor, finger_weights: torch.Tensor | None = None) -> torch.Tensor:
    """Negative mean cosine between a human perturbation and the mapped response in the shared wrist frame
    (dx, dy (F, B, 3)): the direction a finger moves in the hand, which the local-frame term leaves free.
    `finger_weights` (F,) scales each finger's cosines (None: all 1)."""
    u = nnf.normalize(dx, dim=-1, eps=_DIR_EPS)
    w = nnf.normalize(dy, dim=-1, eps=_DIR_EPS)
    cosines = (u * w).sum(-1)
    return -(cosines if finger_weights is None else cosines * finger_weights[:, None]).mean()


def anchor_alignment(mapped_anchors: torch.Tensor, robot_anchors: torch.Tensor) -> torch.Tensor:
    """Mean distance between mapped human anchors and their paired robot anchors (F, M, 3)."""
    return torch.linalg.norm(mapped_anchors - robot_anchors, dim=-1).mean()


def contact_bce(logits: torch.Tensor, labels: torch.Tensor, pos_weight: torch.Tensor | None = None) -> torch.Tensor:
    """Binary cross-entropy of the contact classifier on pre-sigmoid scores (numerically stable);
    `pos_weight` (P,) scales each pair's positive term (negatives / positives balances the classes)."""
    return nnf.binary_cross_entropy_with_logits(logits, labels.to(logits.dtype), pos_weight=pos_weight)
