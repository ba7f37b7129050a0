"""Simulated recordings: an operator moves, a glove measures, `HumanData` comes out.

This is what `anydexrt operator` writes and what benchmarks and the live simulated glove use, so every
consumer sees the same data for the same (operator, seed, sampler, glove).

Samplers (`SAMPLERS`): `trajectory` (default; a continuous recording at the glove rate through
keyframes that mix synergy poses, single-digit exploration and held pinches, as in a calibration
session), `synergy`, `exploration`, `uniform` (independent poses, no timestamps) and `pinch` (the
labelled contact-classifier set: half pinches, the rest non-pinches with 30 % hard negatives) and
`pinch_motion` (a trajectory of held pinches that roll, slide, press or move one digit against the other,
each hold followed by a free synergy pose: the pinch-heavy evaluation, `bench.pinch_study`).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from tqdm import tqdm

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.human.data import concat, rotate_y
from lerobot_anydexrt.human.glove import DEFAULT_PRESET, GloveReading, SimulatedGlove, glove_preset
from lerobot_anydexrt.human.operator import (
    SimulatedOperator,
    exploration_poses,
    keyframes_needed,
    smooth_trajectory,
    synergy_poses,
    uniform_poses,
)
from lerobot_anydexrt.human.pinch import pinch_motion_poses, pinch_poses, pinch_set

SAMPLERS: tuple[str, ...] = ("trajectory", "synergy", "exploration", "uniform", "pinch", "pinch_motion")
TRAJECTORY_SAMPLERS = ("trajectory", "pinch_motion")
DEFAULT_SAMPLER = "trajectory"
# Keyframe mix of a trajectory: synergy poses, single-digit exploration, pinches (held a moment).
TRAJECTORY_MIX = {"synergy": 0.6, "exploration": 0.25, "pinch": 0.15}
# Keyframes per held pinch of a `pinch_motion` trajectory (then one free pose).
PINCH_HOLD_KEYFRAMES = 4
CHUNK = 4096


def trajectory_keyframes(op: SimulatedOperator, k: int, rng: np.random.Generator) -> np.ndarray:
    """`k` keyframes (k, 5, 4) drawn in `TRAJECTORY_MIX` proportions, in random order."""
    counts = rng.multinomial(k, list(TRAJECTORY_MIX.values()))
    frames = np.concatenate(
        [
            synergy_poses(op, counts[0], rng),
            exploration_poses(op, counts[1], rng),
            pinch_poses(op, counts[2], rng),
        ]
    )
    return frames[rng.permutation(k)]


def pinch_motion_keyframes(op: SimulatedOperator, k: int, rng: np.random.Generator) -> np.ndarray:
    """At least `k` keyframes (K, 5, 4): held moving pinches (`pinch_motion_poses`), each followed by a
    free synergy pose, so the pair closes, moves while closed and opens again."""
    block = PINCH_HOLD_KEYFRAMES + 1
    n_holds = -(-k // block)
    holds, _ = pinch_motion_poses(op, n_holds, PINCH_HOLD_KEYFRAMES, rng)
    free = synergy_poses(op, n_holds, rng)
    holds = holds.reshape(n_holds, PINCH_HOLD_KEYFRAMES, 5, 4)
    return np.concatenate([holds, free[:, None]], axis=1).reshape(-1, 5, 4)


def _independent(op: SimulatedOperator, sampler: str, n: int, rng: np.random.Generator) -> np.ndarray:
    if sampler == "pinch":
        return pinch_set(op, n, rng)[0]
    return {"synergy": synergy_poses, "exploration": exploration_poses, "uniform": uniform_poses}[sampler](op, n, rng)


def record(
    op: SimulatedOperator,
    n: int,
    *,
    sampler: str = DEFAULT_SAMPLER,
    seed: int = 0,
    glove: str = DEFAULT_PRESET,
    rate_hz: float | None = None,
    rotate_y_deg: float = 0.0,
    progress: bool | None = False,
) -> GloveReading:
    """`n` samples of `op` measured by a simulated `glove`; `rate_hz` defaults to the glove's rate.
    `progress=None` shows a bar only on a terminal."""
    if sampler not in SAMPLERS:
        raise AnyDexRTError(f"unknown sampler {sampler!r}; use one of {', '.join(SAMPLERS)}.")
    if n < 1:
        raise AnyDexRTError(f"the number of samples must be at least 1, got {n}.")
    preset = glove_preset(glove)
    rate_hz = preset.rate_hz if rate_hz is None else rate_hz
    if not 1.0 <= rate_hz <= 1000.0:
        raise AnyDexRTError(f"the glove rate must lie in 1..1000 Hz, got {rate_hz}.")
    rng = np.random.default_rng([seed, op.index, op.population_seed])
    session = SimulatedGlove(op, preset, seed=seed)
    q_all = t_all = None
    if sampler in TRAJECTORY_SAMPLERS:
        keyframes_of = trajectory_keyframes if sampler == "trajectory" else pinch_motion_keyframes
        keyframes = keyframes_of(op, keyframes_needed(n, rate_hz), rng)
        q_all, t_all = smooth_trajectory(keyframes, n, rng, rate_hz)

    readings = []
    bar = tqdm(total=n, desc=f"operator {op.index}", unit="sample", disable=None if progress is None else not progress)
    with bar:
        for start in range(0, n, CHUNK):
            m = min(CHUNK, n - start)
            if q_all is None:
                q, t = _independent(op, sampler, m, rng), None
            else:
                q, t = q_all[start : start + m], t_all[start : start + m]
            readings.append(session.measure(q, t, held=q_all is None))  # independent poses: no stale repeats
            bar.update(m)

    meta = {**op.describe(), "glove": preset.name, "sampler": sampler, "seed": seed, "rotate_y_deg": rotate_y_deg}
    if sampler in TRAJECTORY_SAMPLERS:
        meta["rate_hz"] = rate_hz
    measured, true = (
        dataclasses.replace(concat([getattr(r, part) for r in readings]), meta=meta) for part in ("measured", "true")
    )
    if rotate_y_deg:
        measured = rotate_y(measured, rotate_y_deg)
    return GloveReading(
        measured=measured,
        true=true,
        q_true=np.concatenate([r.q_true for r in readings]),
        dropped=np.concatenate([r.dropped for r in readings]),
    )
