"""Which finger loses the motion: per-finger GMC / LMC of the pinch study's artifacts beside the vector optimizer.

Validation data only (the pinch-heavy simulated operators 1-4, the pinch study's artifacts trained on operator
0 at seed 0, `bench.pinch_study`): per robot finger, end-to-end GMC / LMC with the contact refinement on and off,
the mapper's own, and dex-retargeting's vector optimizer on the same sampled frames (ε = 5 mm, 4 random
directions), with the share of zero responses end to end. A finger whose GMC and LMC trade against each other
between methods has a tip frame that disagrees with the human's (docs/decisions.md, "Where the end-to-end loss
is").

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_per_finger.py --hands ability inspire \
        --cache /tmp/pinch_cache
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter
from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.hands.tables import sample_table
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.metrics import end_to_end, mapper_level, motion_consistency
from lerobot_anydexrt.settings import cache_dir


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", default=["ability"])
    parser.add_argument("--samples", type=int, default=100, help="validation frames scored per hand")
    parser.add_argument("--cache", default=str(cache_dir() / "pinch_study"), help="the pinch study's artifact cache")
    args = parser.parse_args()
    torch.set_num_threads(1)
    size = pinch_study.StudySize(motion_samples=args.samples)
    train = pinch_study.training_data(size)
    val = pinch_study.datasets(size, operator_palm_length(train[0].keypoints), None)["validation"][0]
    print("Each cell: GMC / LMC (%), zero responses end to end in brackets.\n")
    print("| hand | finger | on | off | mapper | vector |")
    print("|---|---|---|---|---|---|")
    for name in args.hands:
        r, _ = pinch_study.artifact(name, Path(args.cache), size, train)
        pick = pinch_study.subsets(r.hand, val, size)["all"]
        tips, frames = val.tips[pick], val.frames[pick]
        table = sample_table(r.hand, sampler=r.table.sampler, n=r.table.n, seed=r.table.seed)
        responses = {
            "on": end_to_end(pinch_study.with_contact(r, True), r.hand),
            "off": end_to_end(pinch_study.with_contact(r, False), r.hand),
            "mapper": mapper_level(r.map_fingertips, table.tips, table.frames),
            "vector": end_to_end(OptimizationRetargeter(r.hand, "vector").retarget, r.hand),
        }
        results = {k: motion_consistency(respond, tips, frames) for k, respond in responses.items()}
        for j, finger in enumerate(r.hand.fingers):
            cells = []
            for k, res in results.items():
                zero = "" if k == "mapper" else f" ({100 * res.zero_response[j]:.0f} %)"
                cells.append(f"{res.per_finger_gmc[j]:.1f} / {res.per_finger_lmc[j]:.1f}{zero}")
            print(f"| {name} | {finger} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
