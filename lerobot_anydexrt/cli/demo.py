"""`anydexrt demo`: the main job on embedded defaults, no hardware and no files needed.

1. A simulated operator (glove preset `manus`) records free motion and performs the anchor poses.
2. AnyDexRT trains a retargeter for the hand (Wuji by default) from that recording.
3. A *held-out* operator's glove trajectory is retargeted frame by frame; motion consistency (both
   levels of the paper's evaluation) and per-frame speed are printed.
4. Unless `--no-record`, a real headless `lerobot-record` session records a few short episodes with the
   `anydexrt_manus` teleoperator and the mock `anydexrt_flexiv_wuji` robot, and the dataset is read back.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="train a retargeter from the simulated operator, retarget a held-out glove trajectory, record a dataset",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--hand", default="wuji", help="built-in hand name or hand spec YAML (default: wuji)")
    p.add_argument(
        "--train-frames", type=int, default=6000, help="glove frames of the training operator (default: 6000)"
    )
    p.add_argument(
        "--test-frames", type=int, default=1500, help="glove frames of the held-out operator (default: 1500)"
    )
    p.add_argument("--seed", type=int, default=0, help="seed for operators, glove noise and training (default: 0)")
    p.add_argument(
        "--out",
        type=Path,
        default=Path("outputs/demo"),
        help="folder for the artifact and dataset (default: outputs/demo)",
    )
    p.add_argument("--no-record", action="store_true", help="skip the lerobot-record session")
    p.add_argument("--episodes", type=int, default=2, help="episodes of the lerobot-record session (default: 2)")
    p.add_argument("--episode-s", type=float, default=3.0, help="seconds per recorded episode (default: 3)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.glove import SimulatedGlove
    from lerobot_anydexrt.human.operator import SimulatedOperator
    from lerobot_anydexrt.human.recording import record
    from lerobot_anydexrt.retarget.evaluation import evaluate
    from lerobot_anydexrt.retarget.retargeter import Retargeter
    from lerobot_anydexrt.retarget.training import TrainConfig, train

    if args.train_frames < 500 or args.test_frames < 50:
        raise AnyDexRTError(
            "The demo needs at least 500 training and 50 test frames; raise --train-frames / --test-frames."
        )
    hand = load_hand(args.hand)
    trainer_op, tester_op = SimulatedOperator.create(0, args.seed), SimulatedOperator.create(1, args.seed)
    print(
        f"[1/4] operator {trainer_op.index} (hand scale {trainer_op.scale:.2f}) records {args.train_frames} glove "
        "frames and the anchor poses"
    )
    training_data = record(trainer_op, args.train_frames, seed=args.seed, progress=None).measured
    glove = SimulatedGlove(trainer_op, seed=args.seed)
    anchors = human_anchors(trainer_op, np.random.default_rng(args.seed), measure=glove.keypoints)

    print(f"[2/4] training AnyDexRT for {hand.name} ({hand.dof} DoF, fingers {', '.join(hand.fingers)})")
    trained = train(hand, training_data, anchors, TrainConfig(seed=args.seed))
    retargeter = Retargeter.from_trained(trained, hand)
    artifact = retargeter.save(args.out / f"artifact-{hand.name}")

    print(
        f"[3/4] held-out operator {tester_op.index} (hand scale {tester_op.scale:.2f}): retargeting "
        f"{args.test_frames} glove frames"
    )
    test_data = record(tester_op, args.test_frames, seed=args.seed + 1, progress=None).measured
    report = evaluate(retargeter, test_data, n=min(500, args.test_frames), seed=args.seed)
    print(_summary(hand.name, trained.train_seconds, report, artifact))

    if not args.no_record:
        from lerobot_anydexrt.teleoperators.anydexrt_manus.demo_record import record_demo

        print(
            f"[4/4] lerobot-record: {args.episodes} episodes of {args.episode_s:g} s (sim glove, sim tracker, mock "
            f"arm, mock {hand.name} hand)"
        )
        # One dataset folder per run: lerobot-record never overwrites one, and a second `make demo` must work.
        root = args.out / time.strftime("dataset-%Y%m%d-%H%M%S")
        summary = record_demo(root, episodes=args.episodes, episode_s=args.episode_s)
        print(json.dumps(summary, indent=2, default=str))
        print(f"next: lerobot-train --dataset.root={root} (docs/teleop-recording.md; examples/record_with_lerobot.sh)")
    return 0


def _summary(hand: str, train_s: float, report: dict, artifact: Path) -> str:
    lat = report["latency_us"]
    lines = [
        f"  hand {hand}: trained in {train_s:.1f} s, artifact {artifact}",
        f"  motion consistency, end to end (robot FK of the joints): GMC {report['gmc']:.1f}  LMC {report['lmc']:.1f}",
        f"  motion consistency, mapper level (mapped fingertips):   GMC {report['mapper']['gmc']:.1f}  LMC "
        f"{report['mapper']['lmc']:.1f}",
        f"  coverage {100 * report['coverage']:.1f} %, pinch success {_percent(report['pinch']['success_rate'])} on "
        f"{report['pinch']['n']} true pinch frames",
        f"  speed: retarget median {lat['median']:.0f} us, p95 {lat['p95']:.0f} us per frame "
        f"({1e6 / lat['median']:.0f} Hz)",
    ]
    return "\n".join(lines)


def _percent(value: float) -> str:
    return "n/a" if value != value else f"{100 * value:.1f} %"
