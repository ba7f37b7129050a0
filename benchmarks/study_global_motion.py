"""The hand-frame direction term's weight, chosen on validation data: docs/decisions.md ("Global direction").

Per hand and weight (`TrainingConstants.global_motion_weight`), an artifact trained on simulated operator 0
(`bench.pinch_study` training data, seed 0) is scored on the validation operators 1-4 of the pinch-heavy
study: mapper and end-to-end GMC / LMC with the contact refinement off (ε = 5 mm, 4 random directions,
`--samples` frames). `--turned` repeats the end-to-end LMC with training and validation data seen through a
glove turned about y by each given angle (the calibration-free check: the term must not teach the turn).

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_global_motion.py \
        --hands wuji leap allegro shadow ability xhand inspire --weights 0 0.5 1 --turned 90
"""

from __future__ import annotations

import argparse
import dataclasses

import torch

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.bench.protocol import misalignment
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.human.data import rotate
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.metrics import end_to_end, motion_consistency
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.training import TrainConfig, train


def trained(hand, human, anchors, weight: float) -> Retargeter:
    base = TrainConfig(seed=0, progress=False)
    config = dataclasses.replace(base, constants=dataclasses.replace(base.constants, global_motion_weight=weight))
    r = Retargeter.from_trained(train(hand, human, anchors, config), hand)
    r.use_contact = False
    return r


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", default=["wuji", "leap"])
    parser.add_argument("--weights", nargs="+", type=float, default=[0.0, 0.5, 1.0])
    parser.add_argument("--turned", nargs="*", type=float, default=[], help="glove turns about y (degrees)")
    parser.add_argument("--samples", type=int, default=100)
    args = parser.parse_args()
    torch.set_num_threads(1)
    size = pinch_study.StudySize(motion_samples=args.samples)
    human, anchors = pinch_study.training_data(size)
    val = pinch_study.datasets(size, operator_palm_length(human.keypoints), None)["validation"][0]
    print("| hand | weight | glove turn | mapper GMC / LMC | end-to-end GMC / LMC |\n|---|---|---|---|---|")
    for name in args.hands:
        hand = load_hand(name)
        pick = pinch_study.subsets(hand, val, size)["all"]
        for weight in args.weights:
            r = trained(hand, human, anchors, weight)
            mapper = pinch_study.mapper_lmc(r, val, pick)
            e2e = motion_consistency(end_to_end(r.retarget_batch, hand), val.tips[pick], val.frames[pick])
            mapped = f"{mapper['gmc']:.1f} / {mapper['lmc']:.1f}"
            print(f"| {name} | {weight:g} | 0 | {mapped} | {e2e.gmc:.1f} / {e2e.lmc:.1f} |", flush=True)
            for degrees in args.turned:
                turn = misalignment("y", degrees)
                m = turn.as_matrix()
                r_turned = trained(hand, rotate(human, turn), anchors.rotated(turn), weight)
                e2e = motion_consistency(
                    end_to_end(r_turned.retarget_batch, hand), val.tips[pick] @ m.T, m @ val.frames[pick]
                )
                print(f"| {name} | {weight:g} | {degrees:+g}° about y | | - / {e2e.lmc:.1f} |", flush=True)


if __name__ == "__main__":
    main()
