"""Robot anchors (appendix D, P3): the robot side of the paired human-robot anchors, from the hand model.

For each finger and anchor type, joint configurations are generated along a trajectory parameter
t in [0, 1] and their fingertips computed with forward kinematics, so each interpolated human anchor
(same finger, type and t) gets its robot partner:

- lateral rotation: the finger's abduction joints swept across their human-like range (the URDF limits
  within the spec's `abduction_limit_deg`, as in the sample table), flexion at neutral;
- bending: abduction at neutral, flexion joints from straight to bent with beta_1 = beta_2 = lambda beta_3
  (the last of three or more flexion joints gets beta / lambda), beta = t * pi / 2 as in the human P1,
  clipped to the joint limits. For the thumb this is the robot thumb's bending trajectory that the
  operator imitates.

Which joints flex or abduct comes from `hand.roles` (derived from the joint axes, overridable in the
hand spec). Joints shared by several fingers (a wrist or palm joint) stay at neutral, as in the solver.
A finger with no lateral joint of its own (the 1-DoF fingers of Inspire, Ability, XHand's middle to
pinky) gets no lateral pairs: every robot partner of its human sweep would be the same point, and the
term would fold the operator's lateral motion onto it (docs/decisions.md).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Protocol

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands.samplers import human_like_limits

if TYPE_CHECKING:
    from lerobot_anydexrt.human.anchors import AnchorSet

LATERAL, BENDING = "lateral", "bending"
ANCHOR_KINDS: tuple[str, ...] = (LATERAL, BENDING)
# beta_1 = beta_2 = LAMBDA * beta_3 (the paper's choice; Rijpkema & Girard).
DEFAULT_LAMBDA = 2.0
# Proximal flexion at t = 1 (the human bending anchors go from 0 to pi / 2).
BEND_MAX_RAD = math.pi / 2


class _Roles(Protocol):
    flexion: tuple[int, ...]
    flexion_sign: tuple[int, ...]
    abduction: tuple[int, ...]
    abduction_limit: float | None


class AnchorHand(Protocol):
    """What the anchors need of a hand model (`HandModel` satisfies it)."""

    fingers: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    finger_joints: dict[str, np.ndarray]
    roles: dict[str, _Roles]

    def neutral_q(self) -> np.ndarray: ...

    def fingertips(self, q: np.ndarray) -> np.ndarray: ...


def shared_joints(hand: AnchorHand) -> set[int]:
    """Joints that move more than one finger (held at neutral by anchors and solver)."""
    counts: dict[int, int] = {}
    for joints in hand.finger_joints.values():
        for j in set(int(j) for j in joints):
            counts[j] = counts.get(j, 0) + 1
    return {j for j, c in counts.items() if c > 1}


def anchor_kinds(hand: AnchorHand, finger: str) -> tuple[str, ...]:
    """The anchor types that pair `finger` with its robot: lateral needs an abduction joint of its own."""
    own_abduction = set(hand.roles[finger].abduction) - shared_joints(hand)
    return ANCHOR_KINDS if own_abduction else (BENDING,)


def _check(hand: AnchorHand, finger: str, kind: str, t: np.ndarray) -> np.ndarray:
    if finger not in hand.fingers:
        raise AnyDexRTError(f"The hand has no finger '{finger}'; it has {', '.join(hand.fingers)}.")
    if kind not in ANCHOR_KINDS:
        raise AnyDexRTError(f"Unknown anchor type '{kind}'; use one of {', '.join(ANCHOR_KINDS)}.")
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    if t.size == 0 or not np.all(np.isfinite(t)) or t.min() < 0.0 or t.max() > 1.0:
        raise AnyDexRTError("Anchor trajectory parameters t must be finite values in [0, 1].")
    return t


def anchor_configurations(
    hand: AnchorHand, finger: str, kind: str, t: np.ndarray, lam: float = DEFAULT_LAMBDA, bend_max: float = BEND_MAX_RAD
) -> np.ndarray:
    """Joint configurations (K, D) of `finger` along anchor type `kind` at parameters t (K,)."""
    t = _check(hand, finger, kind, t)
    roles = hand.roles[finger]
    shared = shared_joints(hand)
    q = np.tile(hand.neutral_q(), (t.size, 1))
    if kind == LATERAL:
        lower, upper = human_like_limits(hand)
        for j in roles.abduction:
            if j not in shared:
                q[:, j] = lower[j] + t * (upper[j] - lower[j])
        return q
    flexion = [(j, s) for j, s in zip(roles.flexion, roles.flexion_sign) if j not in shared]
    beta = t * bend_max
    for k, (j, sign) in enumerate(flexion):
        angle = beta / lam if len(flexion) >= 3 and k == len(flexion) - 1 else beta
        q[:, j] = np.clip(sign * angle, hand.lower[j], hand.upper[j])
    return q


def robot_anchor_tips(
    hand: AnchorHand, finger: str, kind: str, t: np.ndarray, lam: float = DEFAULT_LAMBDA, bend_max: float = BEND_MAX_RAD
) -> np.ndarray:
    """Robot fingertips (K, 3) of `finger` along anchor type `kind` at parameters t (K,), metres.

    Lateral anchors run from the -y end of the sweep (t = 0, toward the little finger) to the +y end
    (t = 1, toward the thumb), the human convention of `human.anchors`: which way a joint turns is the
    URDF author's choice, so the sweep is evaluated at 1 - t when its upper limit lies at the -y end.
    """
    t = _check(hand, finger, kind, t)
    f = hand.fingers.index(finger)
    if kind == LATERAL:
        ends = np.asarray(
            hand.fingertips(anchor_configurations(hand, finger, kind, np.array([0.0, 1.0]), lam, bend_max))
        )[:, f]
        if ends[1, 1] < ends[0, 1]:
            t = 1.0 - t
    q = anchor_configurations(hand, finger, kind, t, lam, bend_max)
    return np.asarray(hand.fingertips(q), dtype=np.float64)[:, f]


def anchor_pairs(hand: AnchorHand, anchors: AnchorSet) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Paired anchors per robot finger: human tips (K, 3) and robot tips (K, 3), lateral then bending
    (bending only for a finger without a lateral joint, `anchor_kinds`).

    The human side is interpolated (P2: K = 50 lateral, 100 bending); each interpolated anchor's t picks
    its robot partner on the same finger's trajectory of the same type (P3). The robot bends with the
    anchor set's own lambda (`meta["bending_lambda"]`, what the operator was asked to perform), else
    DEFAULT_LAMBDA.
    """
    lam = float(anchors.meta.get("bending_lambda", DEFAULT_LAMBDA))
    dense = anchors.interpolated()
    human, robot = [], []
    for f, finger in enumerate(hand.fingers):
        kinds = anchor_kinds(hand, finger)
        human.append(np.concatenate([dense.tips(kind)[f] for kind in kinds]))
        robot.append(np.concatenate([robot_anchor_tips(hand, finger, kind, dense.t[kind][f], lam) for kind in kinds]))
    return human, robot
