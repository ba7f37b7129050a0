"""Which joints flex and which abduct each finger, read from the fingertip Jacobian at the neutral pose.

Each finger's plane of motion at the neutral pose is spanned by its distal direction e1 and the way
its most distal actuated joint moves the tip; that joint flexes toward the larger side of its range
(human-like joints bend far and hyperextend little), which fixes the palmar side p. A joint *flexes*
the finger when it moves the tip mostly along p (+x for a finger along +z) and *abducts* it when it
moves the tip mostly across the plane (along y); the flexing sign is the sign of that motion along p.
This works for thumbs, whose curl plane need not face the palm normal. A joint that only twists the
straight finger is judged again with the finger half bent (Allegro's abduction joints lie along it).
The human-like sampler and the robot anchors need these roles and no URDF states them; a spec can
override them per finger.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from lerobot_anydexrt.errors import HandSpecError
from lerobot_anydexrt.hands.spec import HandSpec

# A joint moving the tip less than this (per radian) sideways or palmar twists the finger about its own axis:
# it neither flexes nor abducts (LEAP's thumb joint 13 at neutral).
MIN_TIP_SPEED_M_PER_RAD = 5e-3
# Finite-difference step: float32 FK is exact to ~1e-7 m, so the Jacobian is good to ~1e-4 m/rad.
FD_STEP_RAD = 1e-3
# A last joint whose range from neutral differs by less than this fraction either way has no flexing side.
RANGE_ASYMMETRY = 0.1
# PIP and DIP are the last two flexion joints; coupling needs MCP, PIP and DIP all independent.
MIN_FLEXION_JOINTS_FOR_COUPLING = 3


class KinematicHand(Protocol):
    """What the roles are read from: a hand's joints, spec and forward kinematics (`HandModel` satisfies it)."""

    spec: HandSpec
    fingers: tuple[str, ...]
    joint_names: list[str]
    finger_joints: dict[str, np.ndarray]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def dof(self) -> int: ...

    def neutral_q(self) -> np.ndarray: ...

    def fingertips(self, q: np.ndarray) -> np.ndarray: ...

    def fingertip_frames(self, q: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class FingerRoles:
    """Joint roles of one finger, as indices into the hand's actuated joints."""

    flexion: tuple[int, ...]  # proximal -> distal
    flexion_sign: tuple[int, ...]  # +1 where increasing the joint flexes, -1 where it extends
    abduction: tuple[int, ...]
    coupling: tuple[int, int, float] | None  # (pip, dip, ratio): DIP flexion = ratio * PIP flexion
    abduction_limit: float | None = None  # radians either side of neutral in human-like poses (None: URDF range)


def finger_roles(hand: KinematicHand) -> dict[str, FingerRoles]:
    """Roles of every finger: derived from the Jacobian, replaced where the spec overrides them."""
    neutral = hand.neutral_q()
    palmar, lateral = _tip_motion(hand, neutral)
    derived = {}
    for f, finger in enumerate(hand.fingers):
        joints = [int(j) for j in hand.finger_joints[finger]]
        moving = [j for j in joints if np.hypot(palmar[f, j], lateral[f, j]) > MIN_TIP_SPEED_M_PER_RAD]
        flexion = [j for j in moving if abs(palmar[f, j]) >= abs(lateral[f, j])]
        abduction = [j for j in moving if j not in flexion]
        derived[finger] = (joints, flexion, abduction)
    # A joint along the straight finger (Allegro's joint_0.0) only swings it sideways once the finger bends.
    bent = neutral.copy()
    for f, (_, flexion, _) in enumerate(derived.values()):
        for j in flexion:
            bent[j] = (neutral[j] + (hand.upper[j] if palmar[f, j] > 0 else hand.lower[j])) / 2
    bent_palmar, bent_lateral = _tip_motion(hand, bent)
    roles = {}
    for f, (finger, (joints, flexion, abduction)) in enumerate(derived.items()):
        twisting = [j for j in joints if j not in flexion and j not in abduction]
        abduction += [
            j for j in twisting if abs(bent_lateral[f, j]) > max(abs(bent_palmar[f, j]), MIN_TIP_SPEED_M_PER_RAD)
        ]
        spec = hand.spec.fingers[finger]
        override_flexion = _override(hand, finger, "flexion_joints", spec.flexion_joints, joints)
        override_abduction = _override(hand, finger, "abduction_joints", spec.abduction_joints, joints)
        flexion = flexion if override_flexion is None else override_flexion
        abduction = (
            [j for j in joints if j in abduction and j not in flexion]
            if override_abduction is None
            else override_abduction
        )
        sign = tuple(-1 if palmar[f, j] < 0 else 1 for j in flexion)
        coupling = None
        if spec.coupling is not None and len(flexion) >= MIN_FLEXION_JOINTS_FOR_COUPLING:
            coupling = (flexion[-2], flexion[-1], spec.coupling)
        limit = None if spec.abduction_limit_deg is None else float(np.radians(spec.abduction_limit_deg))
        roles[finger] = FingerRoles(tuple(flexion), sign, tuple(abduction), coupling, limit)
    return roles


def _tip_motion(hand: KinematicHand, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tip speed per joint (F, D) along each finger's palmar and lateral directions at pose q."""
    jacobian = _tip_jacobian(hand, q)
    distal = hand.fingertip_frames(q)[..., 0]  # (F, 3)
    palmar, lateral = np.empty(jacobian.shape[::2]), np.empty(jacobian.shape[::2])
    for f, finger in enumerate(hand.fingers):
        direction = _palmar_direction(hand, jacobian[f], distal[f], [int(j) for j in hand.finger_joints[finger]])
        palmar[f], lateral[f] = direction @ jacobian[f], np.cross(direction, distal[f]) @ jacobian[f]
    return palmar, lateral


def _tip_jacobian(hand: KinematicHand, q: np.ndarray) -> np.ndarray:
    """(F, 3, D) central differences of the fingertips at q, all 2D poses in one batched FK call."""
    steps = FD_STEP_RAD * np.eye(hand.dof)
    tips = hand.fingertips(np.concatenate([q + steps, q - steps]).astype(np.float32)).astype(np.float64)
    return np.moveaxis((tips[: hand.dof] - tips[hand.dof :]) / (2 * FD_STEP_RAD), 0, -1)


def _palmar_direction(hand: KinematicHand, jacobian: np.ndarray, distal: np.ndarray, joints: list[int]) -> np.ndarray:
    """Unit palmar direction of a finger, orthogonal to its distal direction, from its tip Jacobian (3, D)."""
    palm = np.array([1.0, 0.0, 0.0])  # fallback: the palm normal of the shared convention
    direction, sign = palm, 1.0
    if joints:
        last = joints[-1]
        motion = jacobian[:, last] - (jacobian[:, last] @ distal) * distal
        q0, lo, hi = hand.neutral_q()[last], hand.lower[last], hand.upper[last]
        asymmetry = (hi - q0) - (q0 - lo)
        if np.linalg.norm(motion) > MIN_TIP_SPEED_M_PER_RAD and abs(asymmetry) > RANGE_ASYMMETRY * (hi - lo):
            direction, sign = motion, np.sign(asymmetry)
    direction = direction - (direction @ distal) * distal
    return sign * direction / max(np.linalg.norm(direction), 1e-12)


def _override(
    hand: KinematicHand, finger: str, key: str, names: tuple[str, ...] | None, joints: list[int]
) -> list[int] | None:
    """Indices of the spec's joint names for `key`, in the finger's proximal -> distal order."""
    if names is None:
        return None
    own = {hand.joint_names[j]: j for j in joints}
    for name in names:
        if name not in own:
            where = hand.spec.source or f"'{hand.spec.name}'"
            raise HandSpecError(
                f"hand spec {where}: fingers.{finger}.{key} names '{name}', which is not an actuated joint moving "
                f"finger '{finger}'; use some of {', '.join(own) or '(none)'}."
            )
    return [j for j in joints if hand.joint_names[j] in names]
