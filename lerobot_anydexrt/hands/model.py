"""`HandModel`: batched, differentiable fingertip forward kinematics of one robot hand.

pytorch-kinematics computes all link frames of the hand (reduced to the links between the root and
the tips) in one pass; mimic joints, which it ignores, are filled in here as a fixed linear map from the
actuated joints. Fingertips get their tip offsets and the spec's base rotation, and each fingertip's
local frame comes from `frames.local_frames_torch` with the palm normal = +x of the shared convention.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import overload

import numpy as np
import pytorch_kinematics as pk
import torch
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError, HandSpecError
from lerobot_anydexrt.frames import local_frames_torch
from lerobot_anydexrt.hands.joint_roles import FingerRoles, finger_roles
from lerobot_anydexrt.hands.spec import HandSpec
from lerobot_anydexrt.hands.urdf import UrdfJoint, UrdfTree, read_urdf
from lerobot_anydexrt.sides import MIRROR_Y

# Two joint origins closer than this are one point for the local-frame rule (2-DoF knuckles).
MIN_SEGMENT_M = 1e-3
# Rows per pytorch-kinematics call: bounds memory (all link transforms are kept) at no cost in speed.
FK_CHUNK = 8192


def _on_axis(toward: torch.Tensor, origin: torch.Tensor, axis: torch.Tensor) -> torch.Tensor:
    """The point of a joint axis nearest to `toward`: the joint's position in the finger's plane of motion.

    URDF joint origins can sit anywhere along the axis (LEAP's sit beside the finger), which would tilt
    the local frame; a zero axis (prismatic joint, root) keeps the origin.
    """
    return origin + ((toward - origin) * axis).sum(-1, keepdim=True) * axis


@dataclass(frozen=True)
class _Compiled:
    """The model's constants as tensors of one dtype and device."""

    chain: pk.Chain
    mimic_matrix: torch.Tensor  # (n_chain_joints, D): chain joint values = q @ M^T + b
    mimic_offset: torch.Tensor  # (n_chain_joints,)
    point_frames: torch.Tensor  # (4F,) chain frame indices: tips, last joints, previous joints, base joints
    joint_axes: torch.Tensor  # (3F, 3) axes of the last, previous and base joints in their frames (0: use the origin)
    tip_offset: torch.Tensor  # (F, 3) in the tip link frame
    base_rotation: torch.Tensor  # (3, 3) URDF root axes -> shared convention (a reflection for a left URDF)
    palm_normal: torch.Tensor  # (3,)


class HandModel:
    """A robot hand: actuated joints (D), fingers (F), fingertip positions and local frames for q (..., D)."""

    def __init__(self, spec: HandSpec):
        self.spec = spec
        if not spec.urdf.is_file():
            raise self._fail(spec.missing_urdf_message())
        tree = read_urdf(spec.urdf)
        self.name = spec.name
        self.fingers: tuple[str, ...] = spec.finger_names
        self.urdf_hash = hashlib.sha256(tree.text.encode("utf-8")).hexdigest()
        paths = self._finger_paths(tree)
        mimic = {j.name: tree.resolve_mimic(j.name) for path in paths.values() for j in path if j.movable}
        masters = {m.master for m in mimic.values()}
        self.joint_names: list[str] = [name for name in tree.joints if name in masters]
        index = {name: i for i, name in enumerate(self.joint_names)}
        self.lower = np.array([tree.joints[n].lower for n in self.joint_names])
        self.upper = np.array([tree.joints[n].upper for n in self.joint_names])
        self.fixed_joints = self._fixed_joint_values(index)
        self.finger_joints: dict[str, np.ndarray] = {}
        for finger, path in paths.items():
            moving = [mimic[j.name].master for j in path if j.movable]
            free = [index[name] for name in dict.fromkeys(moving) if name not in self.fixed_joints]
            self.finger_joints[finger] = np.array(free, dtype=np.int64)
        keep = {j.name for path in paths.values() for j in path}
        self._chain_xml = tree.pruned_xml(spec.root_link, keep)
        try:
            chain = pk.build_chain_from_urdf(self._chain_xml)
        except Exception as exc:  # noqa: BLE001 - the checks above should leave nothing for it to reject
            raise self._fail(
                f"pytorch-kinematics cannot build the finger chains ({type(exc).__name__}: {exc}); check the URDF's "
                "joints."
            ) from None
        chain_joints = chain.get_joint_parameter_names()
        self._mimic_matrix = np.zeros((len(chain_joints), self.dof))
        self._mimic_offset = np.zeros(len(chain_joints))
        for row, name in enumerate(chain_joints):
            self._mimic_matrix[row, index[mimic[name].master]] = mimic[name].multiplier
            self._mimic_offset[row] = mimic[name].offset
        # Which joints each fingertip frame is built from: (last joint, previous distinct joint or root).
        self.frame_joints: dict[str, tuple[str, str]]
        # ... and the joint before the previous one (the four-point frame rule of `frames.py`).
        self.frame_base_joints: dict[str, str]
        self._point_frames, self._joint_axes, self.frame_joints, self.frame_base_joints = self._frame_points(
            chain, paths
        )
        self._compiled_cache: dict[tuple[torch.dtype, torch.device], _Compiled] = {
            (chain.dtype, torch.device("cpu")): self._compile(chain)
        }
        # Flexion / abduction joints and DIP coupling per finger (needs the kinematics above).
        self.roles: dict[str, FingerRoles] = finger_roles(self)

    # --- construction helpers -------------------------------------------------------------------
    def _fail(self, message: str) -> HandSpecError:
        where = self.spec.source or f"'{self.spec.name}'"
        return HandSpecError(f"hand spec {where} (URDF {self.spec.urdf}): {message}")

    def _finger_paths(self, tree: UrdfTree) -> dict[str, list[UrdfJoint]]:
        """Each finger's joints from the root link to its tip link, checked against the URDF."""
        root = self.spec.root_link
        if root not in tree.links:
            raise self._fail(f"root_link '{root}' is not a link of the URDF; use one of its <link> names.")
        paths = {}
        for finger, finger_spec in self.spec.fingers.items():
            tip = finger_spec.tip_link
            if tip not in tree.links:
                raise self._fail(
                    f"fingers.{finger}.tip_link '{tip}' is not a link of the URDF; use one of its <link> names."
                )
            path = tree.path_joints(root, tip)
            if path is None:
                raise self._fail(
                    f"the chain of finger '{finger}' from tip link '{tip}' does not reach root link '{root}'; set "
                    "root_link to an ancestor of every tip link."
                )
            if not any(j.movable for j in path):
                raise self._fail(
                    f"finger '{finger}' has no movable joint between root link '{root}' and tip link '{tip}'; check "
                    "tip_link."
                )
            paths[finger] = path
        return paths

    def _fixed_joint_values(self, index: dict[str, int]) -> dict[str, float]:
        for name, value in self.spec.fixed_joints.items():
            if name not in index:
                raise self._fail(
                    f"fixed_joints names '{name}', which is not an actuated joint of a finger chain; use one of "
                    f"{', '.join(self.joint_names)}."
                )
            lo, hi = self.lower[index[name]], self.upper[index[name]]
            if not lo <= value <= hi:
                raise self._fail(
                    f"fixed_joints.{name} = {value} lies outside the joint's limits [{lo}, {hi}]; pick a value inside."
                )
        return dict(self.spec.fixed_joints)

    def _frame_points(
        self, chain: pk.Chain, paths: dict[str, list[UrdfJoint]]
    ) -> tuple[np.ndarray, np.ndarray, dict[str, tuple[str, str]], dict[str, str]]:
        """Chain frames (4F,) of each finger's tip, last joint, previous distinct joint and the distinct joint
        before that (base), the axes (3F, 3) of the three joints, and their names."""
        with torch.no_grad():
            th = torch.as_tensor(self._mimic_matrix @ self.neutral_q() + self._mimic_offset, dtype=chain.dtype)
            transforms = chain.forward_kinematics_tensor(th[None])[:, 0].double()
        rotation, position = transforms[:, :3, :3], transforms[:, :3, 3]
        frame = chain.frame_to_idx
        no_axis = (0.0, 0.0, 0.0)
        root = (frame[self.spec.root_link], no_axis, f"root link {self.spec.root_link}")

        def point(candidate: tuple[int, tuple[float, float, float], str], toward: torch.Tensor) -> torch.Tensor:
            f, axis, _ = candidate
            return _on_axis(toward, position[f], rotation[f] @ torch.tensor(axis, dtype=torch.float64))

        tips, lasts, prevs, bases, names, base_names = [], [], [], [], {}, {}
        for finger, path in paths.items():
            finger_spec = self.spec.fingers[finger]
            tip = frame[finger_spec.tip_link]
            tip_point = position[tip] + rotation[tip] @ torch.tensor(finger_spec.tip_offset, dtype=torch.float64)
            movable = [
                (frame[j.child], no_axis if j.type == "prismatic" else j.axis, j.name) for j in path if j.movable
            ]
            last_point = point(movable[-1], tip_point)
            if torch.linalg.norm(tip_point - last_point) < MIN_SEGMENT_M:
                raise self._fail(
                    f"the tip of finger '{finger}' ('{finger_spec.tip_link}') lies on the axis of its last joint "
                    f"'{movable[-1][2]}'; choose a tip link at the fingertip or set tip_offset."
                )
            candidates = [*reversed(movable[:-1]), root]
            k = next(
                (
                    i
                    for i, c in enumerate(candidates)
                    if torch.linalg.norm(point(c, last_point) - last_point) >= MIN_SEGMENT_M
                ),
                len(candidates) - 1,
            )
            prev = candidates[k]
            prev_point = point(prev, last_point)
            # The root link is no joint of the flexion chain (Ability's palm origin sits 10 cm away, off the
            # finger's plane): without a third distinct joint the base is the previous joint itself, a zero
            # segment that leaves the frame to the last two segments.
            joints = [
                c
                for c in candidates[k + 1 : -1]
                if torch.linalg.norm(point(c, prev_point) - prev_point) >= MIN_SEGMENT_M
            ]
            base = joints[0] if joints else prev
            tips.append(tip)
            lasts.append(movable[-1])
            prevs.append(prev)
            bases.append(base)
            names[finger] = (movable[-1][2], prev[2])
            base_names[finger] = base[2]
        frames = tips + [c[0] for c in lasts + prevs + bases]
        axes = np.array([c[1] for c in lasts + prevs + bases], dtype=np.float64)
        return np.array(frames, dtype=np.int64), axes, names, base_names

    def _compile(self, chain: pk.Chain) -> _Compiled:
        as_t = lambda a: torch.as_tensor(np.asarray(a), dtype=chain.dtype, device=chain.device)  # noqa: E731
        rotation = Rotation.from_euler("xyz", self.spec.base_rotation).as_matrix()  # URDF rpy: extrinsic x, y, z
        if self.spec.urdf_side == "left":  # a left URDF's geometry, reflected into the right-hand convention
            rotation = MIRROR_Y @ rotation
        return _Compiled(
            chain=chain,
            mimic_matrix=as_t(self._mimic_matrix),
            mimic_offset=as_t(self._mimic_offset),
            point_frames=torch.as_tensor(self._point_frames, device=chain.device),
            joint_axes=as_t(self._joint_axes),
            tip_offset=as_t([self.spec.fingers[f].tip_offset for f in self.fingers]),
            base_rotation=as_t(rotation),
            palm_normal=as_t([1.0, 0.0, 0.0]),
        )

    def _compiled(self, dtype: torch.dtype, device: torch.device) -> _Compiled:
        key = (dtype, device)
        if key not in self._compiled_cache:
            chain = pk.build_chain_from_urdf(self._chain_xml).to(dtype=dtype, device=device)
            self._compiled_cache[key] = self._compile(chain)
        return self._compiled_cache[key]

    # --- public API -------------------------------------------------------------------------------
    @property
    def dof(self) -> int:
        return len(self.joint_names)

    def neutral_q(self) -> np.ndarray:
        """The open hand: every joint at 0 clipped into its limits, fixed joints at their spec values."""
        q = np.clip(0.0, self.lower, self.upper)
        for name, value in self.fixed_joints.items():
            q[self.joint_names.index(name)] = value
        return q

    def chain_constants(self) -> tuple[pk.Chain, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """What a numpy FK of the fingertips needs (`hands.finger_fk`): the float64 chain, the mimic map
        (chain joints = q @ M^T + b), each fingertip's chain frame, its tip offset and the base rotation."""
        chain = self._compiled(torch.float64, torch.device("cpu")).chain
        tip_offsets = np.array([self.spec.fingers[f].tip_offset for f in self.fingers], dtype=np.float64)
        rotation = Rotation.from_euler("xyz", self.spec.base_rotation).as_matrix()
        tips = self._point_frames[: len(self.fingers)]
        return chain, self._mimic_matrix, self._mimic_offset, tips, tip_offsets, rotation

    @overload
    def forward(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]: ...
    @overload
    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]: ...
    def forward(self, q):
        """Fingertips (..., F, 3) and fingertip local frames (..., F, 3, 3) for joints q (..., D).

        Torch in, torch out (differentiable, dtype and device kept); anything else in, numpy out.
        """
        if isinstance(q, torch.Tensor):
            return self._forward(q)
        array = np.asarray(q)
        if not np.issubdtype(array.dtype, np.floating):
            array = array.astype(np.float64)
        with torch.no_grad():
            tips, frames = self._forward(torch.from_numpy(np.ascontiguousarray(array)))
        return tips.numpy(), frames.numpy()

    def fingertips(self, q):
        """Fingertip positions (..., F, 3) in metres, shared frame convention."""
        return self.forward(q)[0]

    def fingertip_frames(self, q):
        """Fingertip local frames (..., F, 3, 3), columns (distal, e3 x e1, palmar)."""
        return self.forward(q)[1]

    def _forward(self, q: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if q.ndim == 0 or q.shape[-1] != self.dof:
            raise AnyDexRTError(
                f"hand '{self.name}' takes joint vectors of length {self.dof} (q[..., {self.dof}]), got shape "
                f"{tuple(q.shape)}."
            )
        if not q.is_floating_point():
            q = q.double()
        compiled = self._compiled(q.dtype, q.device)
        flat = q.reshape(-1, self.dof)
        if flat.shape[0] == 0:
            points = flat.new_zeros((4, 0, len(self.fingers), 3))
        else:
            points = torch.cat([self._points(compiled, chunk) for chunk in flat.split(FK_CHUNK)], dim=1)
        tips, last, prev, base = points
        frames = local_frames_torch(tips, last, prev, base, compiled.palm_normal)
        lead = q.shape[:-1]
        return tips.reshape(*lead, len(self.fingers), 3), frames.reshape(*lead, len(self.fingers), 3, 3)

    def _points(self, c: _Compiled, q: torch.Tensor) -> torch.Tensor:
        """(4, B, F, 3): tips, last, previous and base joints of q (B, D) in the shared frame."""
        th = q @ c.mimic_matrix.T + c.mimic_offset
        transforms = c.chain.forward_kinematics_tensor(th)[c.point_frames]  # (3F, B, 4, 4)
        rotation, position = transforms[..., :3, :3], transforms[..., :3, 3]
        n = len(self.fingers)
        tips = position[:n] + (rotation[:n] @ c.tip_offset[:, None, :, None]).squeeze(-1)
        axes = (rotation[n:] @ c.joint_axes[:, None, :, None]).squeeze(-1)  # (3F, B, 3)
        last = _on_axis(tips, position[n : 2 * n], axes[:n])
        prev = _on_axis(last, position[2 * n : 3 * n], axes[n : 2 * n])
        base = _on_axis(prev, position[3 * n :], axes[2 * n :])
        points = torch.cat([tips, last, prev, base]) @ c.base_rotation.T  # (4F, B, 3)
        return points.reshape(4, n, -1, 3).transpose(1, 2)

    def __repr__(self) -> str:
        return f"HandModel({self.name!r}, dof={self.dof}, fingers={self.fingers})"
