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
        """Tips (n, C, 3) of `fingers` (C,) at joints q (n, D) and d tip / d q (n, C, 3, D), shared frame.

        Few numpy calls per level on purpose: at a few rows each call costs more than its arithmetic."""
        f = np.asarray(fingers)
        joint_map = self.joint_map[f]  # (C, L, D)
        theta = (joint_map @ q.T[None]).transpose(2, 0, 1) + self.joint_offset[f]  # (n, C, L)
        spin = theta * self.revolute[f]
        motion = np.empty(theta.shape + (4, 4))
        motion[...] = np.eye(4)
        motion[..., :3, :3] += np.sin(spin)[..., None, None] * self.skew[f]
        motion[..., :3, :3] += (1 - np.cos(spin))[..., None, None] * self.skew_sq[f]
        motion[..., :3, 3] = (theta * self.prismatic[f])[..., None] * self.axis[f]
        static = self.static[f]  # (C, L, 4, 4)
        frames = np.empty(theta.shape + (4, 4))  # each joint's frame before its motion
        transform = static[:, 0]
        for level in range(self.n_levels):
            if level:
                transform = transform @ static[:, level]
            frames[:, :, level] = transform
            transform = transform @ motion[:, :, level]
        tips = (transform[..., :3, :3] @ self.tip_point[f][..., None])[..., 0] + transform[..., :3, 3]
        origin = frames[..., :3, 3]
        axis = (frames[..., :3, :3] @ self.axis[f][..., None])[..., 0]  # (n, C, L, 3)
        lever = tips[:, :, None] - origin
        columns = np.empty_like(axis)
        columns[..., 0] = axis[..., 1] * lever[..., 2] - axis[..., 2] * lever[..., 1]
        columns[..., 1] = axis[..., 2] * lever[..., 0] - axis[..., 0] * lever[..., 2]
        columns[..., 2] = axis[..., 0] * lever[..., 1] - axis[..., 1] * lever[..., 0]
        columns *= self.revolute[f][..., None]
        columns += self.prismatic[f][..., None] * axis
        jacobian = self.base_rotation @ columns.transpose(0, 1, 3, 2) @ joint_map  # (n, C, 3, D)
        return tips @ self.base_rotation.T, jacobian
