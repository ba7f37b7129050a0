"""Named joint samplers for robot fingertip tables.

`uniform` covers the URDF limits. `human_like` is the one the retargeter needs: uniform samples
hyperextend PIP/DIP joints, which flips the palmar axis of many nearest-sample fingertip frames; keeping
flexion joints on their flexing side, abduction within a human range and coupling DIP to PIP like a human
finger makes those frames match the human ones. Both hold fixed joints still.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands.model import HandModel

Sampler = Callable[[HandModel, int, np.random.Generator], np.ndarray]
"""(hand, n, rng) -> joint samples (n, D) within the hand's limits."""

SAMPLERS: dict[str, Sampler] = {}


def register_sampler(name: str) -> Callable[[Sampler], Sampler]:
    """Decorator adding a sampler to `SAMPLERS` under `name`."""

    def add(sampler: Sampler) -> Sampler:
        SAMPLERS[name] = sampler
        return sampler

    return add


def get_sampler(name: str) -> Sampler:
    if name not in SAMPLERS:
        raise AnyDexRTError(f"unknown joint sampler '{name}'; use one of: {', '.join(SAMPLERS)}.")
    return SAMPLERS[name]


def sample_joints(hand: HandModel, sampler: str, n: int, seed: int = 0, headroom: float = 0.0) -> np.ndarray:
    """n joint configurations (n, D) of `hand` drawn by the named sampler, reproducible from `seed`.

    `headroom` in [0, 0.5): each joint's samples are squeezed affinely into the middle of their own range, that
    fraction of it left free at both ends (a mapper trained on such samples leaves the robot room to follow an
    operator who moves past their calibration session's range).
    """
    if n < 1:
        raise AnyDexRTError(f"the number of joint samples must be at least 1, got {n}.")
    if not 0 <= headroom < 0.5:
        raise AnyDexRTError(f"headroom is a fraction of each joint's range in [0, 0.5), got {headroom!r}.")
    q = get_sampler(sampler)(hand, int(n), np.random.default_rng(seed))
    if headroom == 0:
        return q
    lower, upper = q.min(axis=0), q.max(axis=0)
    return lower + headroom * (upper - lower) + (1 - 2 * headroom) * (q - lower)


def _hold_fixed(hand: HandModel, q: np.ndarray) -> np.ndarray:
    for name, value in hand.fixed_joints.items():
        q[:, hand.joint_names.index(name)] = value
    return q


@register_sampler("uniform")
def uniform(hand: HandModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """Every joint uniform within its URDF limits."""
    return _hold_fixed(hand, rng.uniform(hand.lower, hand.upper, size=(n, hand.dof)))


def human_like_limits(hand: HandModel) -> tuple[np.ndarray, np.ndarray]:
    """Joint limits (D,) of human-like poses: flexion joints between neutral and full flexion, abduction
    joints within their finger's `abduction_limit` of neutral (the spec's `abduction_limit_deg`)."""
    lower, upper = hand.lower.copy(), hand.upper.copy()
    neutral = hand.neutral_q()
    for roles in hand.roles.values():
        for joint, sign in zip(roles.flexion, roles.flexion_sign):
            if sign > 0:
                lower[joint] = neutral[joint]
            else:
                upper[joint] = neutral[joint]
        if roles.abduction_limit is not None:
            for joint in roles.abduction:
                lower[joint] = max(lower[joint], min(neutral[joint] - roles.abduction_limit, upper[joint]))
                upper[joint] = min(upper[joint], max(neutral[joint] + roles.abduction_limit, lower[joint]))
    return lower, upper


@register_sampler("human_like")
def human_like(hand: HandModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """Uniform within `human_like_limits`; DIP = ratio x PIP flexion where coupled."""
    lower, upper = human_like_limits(hand)
    neutral = hand.neutral_q()
    q = rng.uniform(lower, upper, size=(n, hand.dof))
    for roles in hand.roles.values():
        if roles.coupling is None:
            continue
        pip, dip, ratio = roles.coupling
        sign = dict(zip(roles.flexion, roles.flexion_sign))
        pip_flexion = sign[pip] * (q[:, pip] - neutral[pip])
        q[:, dip] = np.clip(neutral[dip] + sign[dip] * ratio * pip_flexion, lower[dip], upper[dip])
    return _hold_fixed(hand, q)
