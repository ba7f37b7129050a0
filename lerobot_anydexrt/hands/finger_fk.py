"""Fingertip positions and their joint Jacobians in plain numpy, for a few rows at a time.

`HandModel.fingertips` (pytorch-kinematics) costs ~1 ms per call whatever the batch, which is too slow for a
per-frame refinement; this walks each finger's serial chain (fixed transforms folded together, revolute and
prismatic joints, mimic joints through the model's linear map) and returns the tips with analytic Jacobians
(revolute column: axis x (tip - joint origin); prismatic: the axis). All fingers are padded to one chain
length (identity transforms, zero axes), so one pass over the levels serves every finger asked for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

_FIXED, _REVOLUTE, _PRISMATIC = 0, 1, 2  # pytorch-kinematics' joint type indices


class FingerKinematics:
    """Numpy fingertip FK of `hand`: `tips_and_jacobians(q (n, D), fingers)` -> tips (n, C, 3), J (n, C, 3, D)."""

    def __init__(self, hand: HandModel):
        chain, mimic_matrix, mimic_offset, tip_frames, tip_offsets, base_rotation = hand.chain_constants()
        statics, kinds, rows, offsets, axes, tails = [], [], [], [], [], []
        for tip in tip_frames:
            pending = np.eye(4)
            level_static, level_kind, level_row, level_offset, level_axis = [], [], [], [], []
            for frame in chain.parents_indices[int(tip)].tolist():
                link, joint = chain.link_offsets[frame], chain.joint_offsets[frame]
                for offset in (link, joint):
                    if offset is not None:
                        pending = pending @ offset[0].double().numpy()
                kind = int(chain.joint_type_indices[frame])
                if kind == _FIXED:
                    continue
                index = int(chain.joint_indices[frame])
                level_static.append(pending)
                level_kind.append(kind)
                level_row.append(mimic_matrix[index])
                level_offset.append(mimic_offset[index])
                level_axis.append(chain.axes[index].double().numpy())
                pending = np.eye(4)
            statics.append(level_static)
            kinds.append(level_kind)
            rows.append(level_row)
            offsets.append(level_offset)
            axes.append(level_axis)
            tails.append(pending)
        n_fingers, n_levels, dof = len(tip_frames), max(len(k) for k in kinds), mimic_matrix.shape[1]
        self.static = np.tile(np.eye(4), (n_fingers, n_levels, 1, 1))
        self.revolute = np.zeros((n_fingers, n_levels))
        self.prismatic = np.zeros((n_fingers, n_levels))
        self.joint_map = np.zeros((n_fingers, n_levels, dof))  # chain joint value = q @ joint_map + joint_offset
        self.joint_offset = np.zeros((n_fingers, n_levels))
        self.axis = np.zeros((n_fingers, n_levels, 3))
        for f in range(n_fingers):
            k = len(kinds[f])
            if k:
                self.static[f, :k] = np.stack(statics[f])
                self.joint_map[f, :k] = np.stack(rows[f])
                self.joint_offset[f, :k] = offsets[f]
                self.axis[f, :k] = np.stack(axes[f])
            self.revolute[f, :k] = np.equal(kinds[f], _REVOLUTE)
            self.prismatic[f, :k] = np.equal(kinds[f], _PRISMATIC)
        # The fixed tail to the tip link and the tip offset, as one point in the last joint's frame.
        tip_points = np.concatenate([np.asarray(tip_offsets, dtype=np.float64), np.ones((n_fingers, 1))], axis=-1)
        self.tip_point = np.einsum("fij,fj->fi", np.stack(tails), tip_points)[:, :3]
        self.base_rotation = np.asarray(base_rotation, dtype=np.float64)
        self.n_levels = n_levels
        # Skew matrices of the axes and their squares: a revolute joint is I + sin K + (1 - cos) K^2.
        x, y, z = self.axis[..., 0], self.axis[..., 1], self.axis[..., 2]
        zero = np.zeros_like(x)
        self.skew = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(*x.shape, 3, 3)
        self.skew_sq = self.skew @ self.skew

    def tips_and_jacobians(self, q: np.ndarray, fingers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tips (n, C, 3) of `fingers` (C,) at joints q (n, D) and d tip / d q (n, C, 3, D), shared frame."""
        f = np.asarray(fingers)
        theta = np.einsum("nd,cld->ncl", q, self.joint_map[f]) + self.joint_offset[f]  # (n, C, L)
        sin, cos = np.sin(theta * self.revolute[f]), np.cos(theta * self.revolute[f])
        motion = np.eye(4) + np.zeros(theta.shape + (4, 4))
        motion[..., :3, :3] += sin[..., None, None] * self.skew[f] + (1 - cos)[..., None, None] * self.skew_sq[f]
        motion[..., :3, 3] = (theta * self.prismatic[f])[..., None] * self.axis[f]
        transform = np.broadcast_to(np.eye(4), theta.shape[:2] + (4, 4))
        origins, world_axes = [], []
        for level in range(self.n_levels):
            transform = transform @ self.static[f, level]
            origins.append(transform[..., :3, 3])
            world_axes.append(np.einsum("ncij,cj->nci", transform[..., :3, :3], self.axis[f, level]))
            transform = transform @ motion[:, :, level]
        tips = np.einsum("ncij,cj->nci", transform[..., :3, :3], self.tip_point[f]) + transform[..., :3, 3]
        origin, axis = np.stack(origins, axis=2), np.stack(world_axes, axis=2)  # (n, C, L, 3)
        columns = self.revolute[f][..., None] * np.cross(axis, tips[:, :, None] - origin)
        columns += self.prismatic[f][..., None] * axis
        jacobian = np.einsum("ncli,cld->ncid", columns, self.joint_map[f])
        return tips @ self.base_rotation.T, np.einsum("ij,ncjd->ncid", self.base_rotation, jacobian)
