"""Training constants compared on validation data: the measurement behind `robot_headroom` and
`global_motion_thumb_factor` (`TrainingConstants`; docs/decisions.md, "Mapper training"), solver settings
on the same artifacts (`--solver-variants`: `SolverConfig` fields, each scored with every training variant),
and the approximated anchors' spread on the real data (`--anchor-spreads`, `simulated_guidance.ANCHOR_SPREAD`).

Validation data only, two kinds:
- sim: each hand trained on simulated operator 0 (seed 0, the pinch study's training data) and scored on the
  pinch-heavy validation operators 1-4, as `bench_pinch.py` does;
- real: the shared real recording's first half (the pinch study's validation half) split in time, trained on its
  first quarter (anchors approximated from it) and scored on its second quarter, which lies outside the training
  poses as a later session does. The recording's second half (test data) is not read.
Per variant (`TrainingConstants` fields over the package's defaults): end-to-end GMC / LMC with the contact
refinement on and off (all frames and true pinch frames), the mapper's own, pinch success and false closures
(100 sampled frames, ε = 5 mm).

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_training_constants.py \
        --hands wuji leap --data sim real --variants '[{"robot_headroom": 0}, {}, {"robot_headroom": 0.2}]'
    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_training_constants.py \
        --hands wuji --data real --solver-variants '[{}, {"ik_iters": 1}, {"ik_iters": 3}]'
    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_training_constants.py \
        --hands wuji --data real --anchor-spreads 1 1.5 2
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import torch

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.human.data import load_human
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.simulated_guidance import ANCHOR_SPREAD, approximate_human_anchors
from lerobot_anydexrt.retarget.solver import SolverConfig
from lerobot_anydexrt.retarget.training import TrainConfig, TrainingConstants, train


def validation(kind: str, size: pinch_study.StudySize, anchor_spread: float = ANCHOR_SPREAD):
    """(training data, scored recording) of one kind of validation data; the real data's anchors are approximated
    (`approximate_human_anchors`, its box widened `anchor_spread` times)."""
    if kind == "sim":
        data = pinch_study.training_data(size)
        scored = pinch_study.datasets(size, operator_palm_length(data[0].keypoints), None)["validation"][0]
        return data, scored
    path = pinch_study.shared_real_recording()
    if path is None:
        raise SystemExit("the shared real recording is not there; set ANYDEXRT_HAND_DIR to ../shared/hands.")
    real = load_human(path)
    first_half = real.select(slice(0, len(real) // 2))
    quarter = len(first_half) // 2
    human, later = first_half.select(slice(0, quarter)), first_half.select(slice(quarter, None))
    scored = pinch_study.Recording(
        "real, first half's second quarter", later.fingertips, later.frames, later.fingertips, False
    )
    return (human, approximate_human_anchors(human, spread=anchor_spread)), scored


def _gl(m: dict | None) -> str:
    return "n/a" if m is None else f"{m['gmc']:.1f} / {m['lmc']:.1f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", default=["wuji"])
    parser.add_argument("--variants", default="[{}]", help="JSON list of TrainingConstants fields; {} is the default")
    parser.add_argument("--solver-variants", default="[{}]", help="JSON list of SolverConfig fields; {}: default")
    parser.add_argument("--data", nargs="+", choices=("sim", "real"), default=["sim", "real"])
    parser.add_argument("--samples", type=int, default=100, help="sampled frames per subset")
    parser.add_argument(
        "--anchor-spreads",
        type=float,
        nargs="+",
        default=[ANCHOR_SPREAD],
        help="real data: approximated anchors' spread",
    )
    args = parser.parse_args()
    torch.set_num_threads(1)
    size = pinch_study.StudySize(motion_samples=args.samples)
    print(
        "| hand | data | variant | solver | on: all | on: pinch | off: all | off: pinch | mapper | pinch success "
        "| false closures |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    runs = [(kind, spread) for kind in args.data for spread in (args.anchor_spreads if kind == "real" else [None])]
    for kind, spread in runs:
        data, scored = validation(kind, size, ANCHOR_SPREAD if spread is None else spread)
        for name in args.hands:
            hand = load_hand(name)
            for variant in json.loads(args.variants):
                constants = dataclasses.replace(TrainingConstants(), **variant)
                config = TrainConfig(seed=size.seed, progress=False, constants=constants)
                r = Retargeter.from_trained(train(hand, *data, config), hand)
                label = variant if spread is None else {**variant, "anchor_spread": spread}
                for solver in json.loads(args.solver_variants):
                    r.use_solver(dataclasses.replace(SolverConfig(), **solver))
                    res = pinch_study.evaluate_anydexrt(r, scored, size, pinch_study.closable_pairs(r.templates))
                    on, off, pinch = res["on"]["motion"], res["off"]["motion"], res["on"]["pinch"]
                    success = "n/a" if pinch["success"] is None else f"{100 * pinch['success']:.1f} %"
                    print(
                        f"| {name} | {kind} | {json.dumps(label)} | {json.dumps(solver)} | {_gl(on['all'])} | "
                        f"{_gl(on['pinch'])} | {_gl(off['all'])} | {_gl(off['pinch'])} | {_gl(res['mapper'])} | "
                        f"{success} | {100 * pinch['false_closure']:.2f} % |",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
