"""How far apart the glove reads a pair that truly pinches: the measurement behind the touch rule's gaps.

On the pinch study's validation operators (1-4, pinch-heavy, manus glove model, scaled to the training
operator's palm as the runtime's size match does), every thumb-finger pair of every frame: for glove gaps
below each threshold, the share of pairs whose true gap is a pinch (< 15 mm), under 20 mm and over 30 mm (a
false closure if pulled), and the share of true pinches the threshold catches (`ContactConfig.touch_gap_m`,
`touch_fade_m`; docs/decisions.md, "Contact refinement").

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_touch_gap.py
"""

from __future__ import annotations

import argparse

import numpy as np

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.human.pinch import CONTACT_DISTANCE_M

NEAR_M, FAR_M = 0.02, 0.03


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--thresholds-mm", type=float, nargs="+", default=[8, 9, 10, 11, 12, 13, 14, 15])
    args = parser.parse_args()
    size = pinch_study.StudySize()
    train = pinch_study.training_data(size)
    (data,) = pinch_study.datasets(size, operator_palm_length(train[0].keypoints), None)["validation"]
    true_gap = np.linalg.norm(data.true_tips[:, 1:] - data.true_tips[:, :1], axis=-1).ravel()
    glove_gap = np.linalg.norm(data.tips[:, 1:] - data.tips[:, :1], axis=-1).ravel()
    pinch = true_gap < CONTACT_DISTANCE_M
    print(f"{data.name}: {len(true_gap)} thumb-finger pairs, {pinch.sum()} true pinches")
    print("| glove gap below | pairs | true pinch | true gap < 20 mm | true gap > 30 mm | true pinches caught |")
    print("|---|---|---|---|---|---|")
    for mm in args.thresholds_mm:
        below = glove_gap < mm / 1000
        print(
            f"| {mm:g} mm | {below.sum()} | {100 * pinch[below].mean():.1f} % | "
            f"{100 * (true_gap[below] < NEAR_M).mean():.1f} % | {(true_gap[below] > FAR_M).sum()} | "
            f"{100 * below[pinch].mean():.1f} % |"
        )


if __name__ == "__main__":
    main()
