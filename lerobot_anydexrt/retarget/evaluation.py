"""One evaluation of a trained `Retargeter` on human data: every figure `anydexrt eval` prints.

Both levels of the paper's evaluation side by side: end to end (FK of the solved joints, what the robot
does) and mapper level (the mapped targets, each with the frame of its nearest robot sample), plus the
mapped extent (a collapsed map scores well on mapper LMC alone), coverage, pinch and per-frame latency.
"""

from __future__ import annotations

import time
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

if TYPE_CHECKING:
    from lerobot_anydexrt.human.data import HumanData
    from lerobot_anydexrt.metrics.response import Respond
    from lerobot_anydexrt.retarget.retargeter import Retargeter

# Uniform joint samples for the coverage workspace (the paper's protocol: >= 20k).
COVERAGE_SAMPLES = 20_000


def mapper_response(retargeter: Retargeter) -> Respond:
    """The retargeter's mapper-level response (`metrics.mapper_level`), robot frames from its solver's sample table."""
    ref = retargeter.table
    table = sample_table(retargeter.hand, sampler=ref.sampler, n=ref.n, seed=ref.seed)
    return mapper_level(retargeter.map_fingertips, table.tips, table.frames)


def latency_us(retargeter: Retargeter, tips: np.ndarray, repeat: int = 1) -> dict[str, float]:
    """Median and p95 of the stateful per-frame `retarget` over a sequence of frames (5, 3), microseconds."""
    times = []
    for _ in range(repeat):
        retargeter.reset()
        for frame in tips:
            start = time.perf_counter()
            retargeter.retarget(frame)
            times.append(time.perf_counter() - start)
    retargeter.reset()
    t = np.array(times) * 1e6
    return {"median": float(np.median(t)), "p95": float(np.percentile(t, 95)), "n": int(t.size)}


def evaluate(retargeter: Retargeter, human: HumanData, n: int = 500, seed: int = 0) -> dict[str, Any]:
    """Metrics on up to `n` frames of `human` (picked with `seed`); plain floats for JSON."""
    rng = np.random.default_rng(seed)
    pick = np.sort(rng.choice(len(human), size=min(n, len(human)), replace=False))
    tips, frames = human.fingertips[pick], human.frames[pick]
    hand = retargeter.hand
    e2e = end_to_end(retargeter.step_batch, hand)
    mapper = mapper_response(retargeter)
    end, mapped = motion_consistency(e2e, tips, frames, seed=seed), motion_consistency(mapper, tips, frames, seed=seed)
    robot_tips = respond_tips(e2e, tips)
    uniform = sample_table(hand, sampler="uniform", n=COVERAGE_SAMPLES, seed=seed)
    coverage = workspace_coverage(uniform.tips, robot_tips)
    # Pinch frames are chosen by what the hand really did when the data know it (a simulated glove's
    # truth): gloves lose contact exactly at pinches, and selecting by the measurement would hide that.
    truth = tips if human.true_fingertips is None else human.true_fingertips[pick]
    pinch = pinch_metrics(truth, robot_tips)
    extent = np.ptp(retargeter.map_fingertips(tips), axis=0).max(axis=-1)
    per_finger = end.summary()["per_finger"]
    for j, finger in enumerate(hand.fingers):
        per_finger[finger] |= {
            "mapper_gmc": float(mapped.per_finger_gmc[j]),
            "mapper_lmc": float(mapped.per_finger_lmc[j]),
            "mapped_extent_mm": float(extent[j] * 1000),
        }
    return {
        "hand": hand.name,
        "n_frames": int(len(pick)),
        "gmc": end.gmc,
        "lmc": end.lmc,
        "mapper": {"gmc": mapped.gmc, "lmc": mapped.lmc},
        "per_finger": per_finger,
        "coverage": coverage.coverage,
        "pinch": {
            "n": pinch.n_total,
            "success_rate": pinch.overall_success_rate,
            "median_distance_mm": pinch.overall_median_distance * 1000,
            "selected_by": "measured" if human.true_fingertips is None else "true",
        },
        "latency_us": latency_us(retargeter, tips),
    }
