"""One evaluation of one fitted method on the held-out operators: every number a benchmark row needs.

The same routine scores every method, so the averaging, the perturbation directions (seed 0 for every
method and training seed) and the frame look-up are identical across rows:

- motion consistency per operator at both levels of the paper's evaluation: end to end (FK of the solved
  joints, what the robot does) and, for methods with a mapper, mapper level (mapped tips, each with the
  frame of its nearest human-like robot sample - the same table for every method);
- C-space coverage and pinch success of the end-to-end fingertips; the mapped extent beside mapper LMC
  (a collapsed map scores well on mapper LMC alone);
- per-frame latency of the stateful call, batch 1, one torch thread (`retarget.evaluation.latency_us`);
- the retargeted positions of fixed frames, compared over seeds for the stability figure, and optionally
  the fingertip clouds drawn per hand.

Unperturbed solves are memoised, so coverage and positions reuse the solutions the motion metric
already computed (an optimiser solve costs milliseconds).
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np

from lerobot_anydexrt.hands.tables import sample_table
from lerobot_anydexrt.metrics import (
    end_to_end,
    mapper_level,
    motion_consistency,
    pinch_metrics,
    respond_tips,
    workspace_coverage,
)
from lerobot_anydexrt.retarget.evaluation import COVERAGE_SAMPLES, latency_us

if TYPE_CHECKING:
    from lerobot_anydexrt.bench.methods import Fitted
    from lerobot_anydexrt.bench.protocol import TestSet
    from lerobot_anydexrt.bench.sizes import BenchSize
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.metrics import MotionResult

# Perturbation directions are drawn with this seed for every method and training seed.
DIRECTION_SEED = 0


class _MemoRetarget:
    """`retarget` with the solutions of unperturbed batches (q_init None) remembered by content."""

    def __init__(self, retarget: Any) -> None:
        self._retarget, self._memo = retarget, {}

    def __call__(self, x: np.ndarray, q_init: np.ndarray | None = None) -> np.ndarray:
        if q_init is not None:
            return self._retarget(x, q_init)
        key = np.ascontiguousarray(x, dtype=np.float64).tobytes()
        if key not in self._memo:
            self._memo[key] = self._retarget(x, None)
        return self._memo[key]


def _motion(result: MotionResult) -> dict[str, Any]:
    return {
        "gmc": result.gmc,
        "lmc": result.lmc,
        "zero_response": float(result.zero_response.mean()),
        "per_finger_lmc": result.per_finger_lmc.tolist(),
    }


def _mean_over(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Operator-mean of the motion summaries (each operator weighs the same)."""
    return {
        "gmc": float(np.mean([r["gmc"] for r in rows])),
        "lmc": float(np.mean([r["lmc"] for r in rows])),
        "zero_response": float(np.mean([r["zero_response"] for r in rows])),
        "per_finger_lmc": np.mean([r["per_finger_lmc"] for r in rows], axis=0).tolist(),
    }


def evaluate(
    fitted: Fitted, hand: HandModel, tests: list[TestSet], size: BenchSize, full: bool = True, clouds: bool = False
) -> dict[str, Any]:
    """Scores of `fitted` on `tests`; `full=False` keeps motion consistency only (calibration sweeps)."""
    table = sample_table(hand)
    e2e = end_to_end(_MemoRetarget(fitted.retarget), hand)
    mapper = None if fitted.map_fingertips is None else mapper_level(fitted.map_fingertips, table.tips, table.frames)
    operators = []
    for test in tests:
        tips, frames = test.motion.fingertips, test.motion.frames
        row: dict[str, Any] = {"operator": test.name, "hand_scale": test.hand_scale}
        for level, respond in (("end_to_end", e2e), ("mapper", mapper)):
            if respond is not None:
                row[level] = _motion(motion_consistency(respond, tips, frames, n_dirs=size.n_dirs, seed=DIRECTION_SEED))
        operators.append(row)
    out: dict[str, Any] = {"operators": operators, "end_to_end": _mean_over([r["end_to_end"] for r in operators])}
    if mapper is not None:
        out["mapper"] = _mean_over([r["mapper"] for r in operators])
    if not full:
        return out

    human = np.concatenate([t.motion.fingertips for t in tests])
    robot = respond_tips(e2e, human)
    uniform = sample_table(hand, sampler="uniform", n=COVERAGE_SAMPLES, seed=0)
    out["coverage"] = workspace_coverage(uniform.tips, robot).coverage
    pinch = pinch_metrics(
        np.concatenate([t.pinch_true for t in tests]), respond_tips(e2e, np.concatenate([t.pinch for t in tests]))
    )
    out["pinch"] = {
        "n": pinch.n_total,
        "success_rate": pinch.overall_success_rate,
        "median_distance_mm": pinch.overall_median_distance * 1000,
    }
    if fitted.map_fingertips is not None:
        out["mapped_extent_mm"] = float(np.ptp(fitted.map_fingertips(human), axis=0).max(axis=-1).mean() * 1000)
    out["latency_us"] = _one_thread_latency(fitted, tests[0].trajectory[: size.latency_frames])
    n_pos = min(size.stability_frames, len(tests[0].motion))
    out["positions"] = np.round(robot[:n_pos], 6).tolist()
    if clouds:
        n_c = min(size.cloud_frames, len(human))
        out["clouds"] = {
            "human": np.round(human[:n_c, : len(hand.fingers)], 5).tolist(),
            "robot": np.round(robot[:n_c], 5).tolist(),
            **({"mapped": np.round(fitted.map_fingertips(human[:n_c]), 5).tolist()} if fitted.map_fingertips else {}),
        }
    return out


def _one_thread_latency(fitted: Fitted, frames: np.ndarray) -> dict[str, float]:
    """Per-frame latency of the stateful call over `frames` in order, with torch limited to one thread."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        fitted.reset()
        fitted.step(frames[0])  # first call warms caches
        return latency_us(SimpleNamespace(reset=fitted.reset, retarget=fitted.step), frames)
    finally:
        torch.set_num_threads(threads)
