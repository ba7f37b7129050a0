"""Simulated operators and the ways they move: human data with a known true pose, without a glove.

An operator is one person's hand: a scale in 0.85-1.15 of the average, a few percent of per-segment
variation, their own ranges of motion and their own DIP/PIP coupling (`human.skeleton`). Operators are
identified by (population seed, index), so operator 3 is the same person in every recording; the poses of a
recording come from a separate seeded Generator.

Pose samplers return joint angles `q (n, 5, 4)` (`skeleton.JOINTS` layout) inside the operator's ranges:
- `uniform_poses`: every joint independently uniform in range (covers the extremes);
- `synergy_poses`: whole-hand closure and spread (the first grasp synergies) plus per-digit and per-joint
  deviations, DIP following PIP;
- `exploration_poses`: one digit at a time sweeps its range while the others rest, as an operator asked to
  "move each finger through its range" does;
- `smooth_trajectory`: keyframe poses joined by shape-preserving interpolation, sampled at a glove rate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator

from lerobot_anydexrt.human.skeleton import HAND_LENGTH_M, N_DIGIT_JOINTS, N_DIGITS, HandSkeleton

SCALE_RANGE = (0.85, 1.15)
SEGMENT_SD = 0.03  # per-segment length variation between people
RANGE_VARIATION = 0.1  # each range limit scaled by U(1 - v, 1 + v)
DIP_PIP_RATIO_RANGE = (0.45, 0.8)  # Rijpkema & Girard 2/3; glove data lower
GLOVE_RATE_RANGE_HZ = (90.0, 120.0)

_DIP_NOISE_RAD = np.deg2rad(4.0)
# Fraction of each joint's upper limit reached in a full fist (thumb: CMC flexion, abduction, MP, IP).
_FIST = np.array([[0.7, 0.6, 0.8, 0.8]] + [[0.0, 0.95, 0.95, 0.95]] * 4)
# Spread direction per digit and joint, in units of the joint's limit on that side: fingers fan out
# (index toward the thumb, ring and little away), the thumb extends radially and lifts.
_SPREAD = np.array([[-1.0, 0.4, 0.0, 0.0], [1.0, 0, 0, 0], [0.2, 0, 0, 0], [-1.0, 0, 0, 0], [-1.0, 0, 0, 0]])
# Which joint follows another at the operator's DIP/PIP ratio: finger DIP (col 3) follows PIP (col 2).
_COUPLED = np.array([False] + [True] * 4)


@dataclass(frozen=True)
class SimulatedOperator:
    """One simulated person: a hand skeleton and the way their distal joints follow the proximal ones."""

    index: int
    population_seed: int
    skeleton: HandSkeleton
    dip_pip_ratio: float

    @classmethod
    def create(cls, index: int = 0, population_seed: int = 0) -> SimulatedOperator:
        """Operator `index` of population `population_seed` (the same arguments give the same person)."""
        if index < 0:
            raise ValueError(f"operator index must be >= 0, got {index}")
        rng = np.random.default_rng([population_seed, index])
        scale = float(rng.uniform(*SCALE_RANGE))
        base = HandSkeleton.from_anthropometry(scale)
        limits = np.stack([base.lower, base.upper], axis=-1)
        limits = limits * rng.uniform(1 - RANGE_VARIATION, 1 + RANGE_VARIATION, limits.shape)
        skeleton = base.with_ranges(limits[..., 0], limits[..., 1]).varied(rng, SEGMENT_SD)
        return cls(index, population_seed, skeleton, float(rng.uniform(*DIP_PIP_RATIO_RANGE)))

    @property
    def scale(self) -> float:
        return float(self.skeleton.hand_length / HAND_LENGTH_M)

    def couple(self, q: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """Poses whose finger DIP joints follow PIP at this operator's ratio (with a little scatter), clipped
        into range: people cannot move DIP on its own."""
        q = q.copy()
        scatter = rng.normal(0.0, _DIP_NOISE_RAD, q.shape[:-1])
        q[..., 3] = np.where(_COUPLED, self.dip_pip_ratio * q[..., 2] + scatter, q[..., 3])
        return self.skeleton.clip(q)

    def describe(self) -> dict[str, float | int]:
        """JSON-friendly identity for file metadata."""
        return {
            "operator": self.index,
            "population_seed": self.population_seed,
            "hand_scale": round(self.scale, 4),
            "dip_pip_ratio": round(self.dip_pip_ratio, 4),
        }


def operators(n: int, seed: int = 0, start: int = 0) -> list[SimulatedOperator]:
    """`n` distinct operators `start .. start + n - 1` of population `seed` (disjoint index ranges give
    held-out operators)."""
    return [SimulatedOperator.create(start + k, seed) for k in range(n)]


def uniform_poses(op: SimulatedOperator, n: int, rng: np.random.Generator) -> np.ndarray:
    """Every joint independently uniform within the operator's range."""
    return rng.uniform(op.skeleton.lower, op.skeleton.upper, (n, N_DIGITS, N_DIGIT_JOINTS))


def synergy_poses(
    op: SimulatedOperator, n: int, rng: np.random.Generator, closure_range: tuple[float, float] = (0.0, 1.0)
) -> np.ndarray:
    """Poses from whole-hand closure and spread plus per-digit and per-joint deviations."""
    sk = op.skeleton
    closure = rng.uniform(*closure_range, (n, 1, 1))
    spread = rng.uniform(-0.3, 1.0, (n, 1, 1)) * (1.0 - closure)  # a closing hand draws its fingers in
    per_digit = closure + rng.normal(0.0, 0.2, (n, N_DIGITS, 1))
    per_joint = np.clip(per_digit + rng.normal(0.0, 0.12, (n, N_DIGITS, N_DIGIT_JOINTS)), -0.15, 1.0)
    spread_limit = np.where(_SPREAD >= 0, sk.upper, -sk.lower)
    q = per_joint * _FIST * sk.upper + spread * _SPREAD * spread_limit
    return op.couple(q, rng)


def exploration_poses(op: SimulatedOperator, n: int, rng: np.random.Generator) -> np.ndarray:
    """One digit per pose anywhere in its range (DIP following PIP), the other digits relaxed."""
    q = synergy_poses(op, n, rng, closure_range=(0.05, 0.3))
    digit = rng.integers(0, N_DIGITS, n)
    rows = np.arange(n)
    q[rows, digit] = rng.uniform(op.skeleton.lower[digit], op.skeleton.upper[digit])
    return op.couple(q, rng)


def smooth_trajectory(
    keyframes: np.ndarray,
    n: int,
    rng: np.random.Generator,
    rate_hz: float = 120.0,
    move_s: tuple[float, float] = (0.3, 0.9),
    hold_s: tuple[float, float] = (0.0, 0.3),
) -> tuple[np.ndarray, np.ndarray]:
    """`n` samples at `rate_hz` (joints (n, 5, 4), timestamps (n,) s) moving through `keyframes`
    (K, 5, 4) in order: each takes U(move_s) seconds to reach and is held for U(hold_s). Shape-preserving
    (PCHIP) interpolation never overshoots a keyframe, so the motion stays within range. Raises
    ValueError when the keyframes end before `n` samples."""
    if rate_hz <= 0:
        raise ValueError(f"rate must be positive, got {rate_hz}")
    k = len(keyframes)
    moves = rng.uniform(*move_s, k)
    holds = rng.uniform(*hold_s, k)
    # Each keyframe becomes two knots (reached, left) so a hold is a flat stretch.
    arrive = np.cumsum(moves + np.concatenate([[0.0], holds[:-1]]))
    knots_t = np.stack([arrive, arrive + holds], axis=1).reshape(-1)
    knots_q = np.repeat(keyframes, 2, axis=0)
    keep = np.concatenate([[True], np.diff(knots_t) > 0])  # zero holds give duplicate knots
    t = np.arange(n) / rate_hz + knots_t[0]
    if t[-1] > knots_t[-1]:
        raise ValueError(f"{k} keyframes last {knots_t[-1] - knots_t[0]:.1f} s, fewer than {n} samples at {rate_hz} Hz")
    q = PchipInterpolator(knots_t[keep], knots_q[keep].reshape(keep.sum(), -1))(t)
    return q.reshape(n, N_DIGITS, N_DIGIT_JOINTS), t - t[0]


def keyframes_needed(n: int, rate_hz: float, move_s: tuple[float, float] = (0.3, 0.9)) -> int:
    """Enough keyframes for `n` samples at `rate_hz` whatever the random move times."""
    return int(np.ceil(n / rate_hz / move_s[0])) + 2
