"""A soft bound on the human input at run time: the measurement behind leaving it out.

Later poses past the calibration session's range map past the robot's reach, where the robot follows only
part of a motion ("Where the end-to-end loss is", docs/decisions.md). This study squashes each human
fingertip softly into the training session's box before the mapper (per finger, along the box's principal
axes: a coordinate u past the box's half range reads 1 + k tanh((|u| - 1) / k), so the input never leaves
the box by more than k half ranges and motion past it still moves the tip), and scores the pipeline on the
validation data of `study_training_constants.py` (sim: operators 1-4 on the artifact trained on operator 0;
real: the shared recording's first half, trained on its first quarter, scored on its second).

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_input_bound.py --hands wuji \
        --data real --softness 0 0.3 1
"""

from __future__ import annotations

import argparse
from collections.abc import Callable

import numpy as np
import torch
from study_training_constants import _gl, validation

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.training import TrainConfig, train


def principal_box(tips: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Each finger's box of a cloud (N, F, 3) along its principal axes: mean (F, 3), axes (F, 3, 3) as
    columns, centre (F, 3) and half ranges (F, 3) in those axes."""
    mean = tips.mean(0)
    _, axes = np.linalg.eigh(np.einsum("nfi,nfj->fij", tips - mean, tips - mean))
    along = np.einsum("nfi,fij->nfj", tips - mean, axes)
    lo, hi = along.min(0), along.max(0)
    return mean, axes, (lo + hi) / 2, np.maximum((hi - lo) / 2, 1e-4)


def box_coordinates(x: np.ndarray, box) -> np.ndarray:
    """Human tips (B, 5, 3) of the box's F fingers in its axes, in half ranges from its centre (B, F, 3)."""
    mean, axes, centre, half = box
    return (np.einsum("nfi,fij->nfj", x[:, : len(mean)] - mean, axes) - centre) / half


def bounded(map_fn: Callable[[np.ndarray], np.ndarray], box, softness: float) -> Callable[[np.ndarray], np.ndarray]:
    """`map_fn` (human tips (B, 5, 3) -> mapped targets) reading each of the box's F fingers squashed softly into it."""
    mean, axes, centre, half = box
    n_fingers = len(mean)

    def run(x: np.ndarray) -> np.ndarray:
        u = box_coordinates(x, box)
        size = np.abs(u)
        u = np.sign(u) * np.where(size > 1, 1 + softness * np.tanh((size - 1) / softness), size)
        x = np.array(x, dtype=np.float64, copy=True)
        x[:, :n_fingers] = mean + np.einsum("fij,nfj->nfi", axes, u * half + centre)
        return map_fn(x)

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", default=["wuji"])
    parser.add_argument("--data", nargs="+", choices=("sim", "real"), default=["sim", "real"])
    parser.add_argument("--softness", type=float, nargs="+", default=[0, 0.1, 0.3, 1], help="k; 0: no bound")
    parser.add_argument("--samples", type=int, default=100, help="sampled frames per subset")
    args = parser.parse_args()
    torch.set_num_threads(1)
    size = pinch_study.StudySize(motion_samples=args.samples)
    print("| hand | data | k | frames past the box, per finger | on: all | off: all | mapper |")
    print("|---|---|---|---|---|---|---|")
    for kind in args.data:
        data, scored = validation(kind, size)
        for name in args.hands:
            hand = load_hand(name)
            r = Retargeter.from_trained(train(hand, *data, TrainConfig(seed=size.seed, progress=False)), hand)
            box = principal_box(np.asarray(data[0].fingertips)[:, : r.n_fingers])
            outside = np.abs(box_coordinates(scored.tips, box)).max(-1) > 1
            past = " ".join(f"{100 * v:.0f} %" for v in outside.mean(0))
            unbounded = r._map
            for k in args.softness:
                r._map = bounded(unbounded, box, k) if k > 0 else unbounded
                res = pinch_study.evaluate_anydexrt(r, scored, size, pinch_study.closable_pairs(r.templates))
                print(
                    f"| {name} | {kind} | {k:g} | {past} | {_gl(res['on']['motion']['all'])} | "
                    f"{_gl(res['off']['motion']['all'])} | {_gl(res['mapper'])} |",
                    flush=True,
                )
            r._map = unbounded


if __name__ == "__main__":
    main()
