"""`anydexrt reretarget`: rewrite a recorded dataset's hand actions for another hand or a newer calibration."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "reretarget",
        help="rewrite the hand actions of a recorded LeRobotDataset from its raw glove stream",
        description="Replay the raw glove fingertips saved in every episode of ROOT (recorded with "
        "--teleop.type=anydexrt_manus) through the teleoperator's retargeting and safety pipeline for HAND, "
        "and write a new LeRobotDataset at ROOT2 with the same episodes, tasks, timestamps and other features.",
    )
    p.add_argument("--dataset", required=True, metavar="ROOT", help="root folder of the recorded dataset")
    p.add_argument(
        "--hand",
        required=True,
        help="robot hand to retarget to: a built-in name (see `anydexrt hands`) or a hand spec YAML",
    )
    p.add_argument(
        "--artifact",
        metavar="DIR",
        help="retargeter artifact to use; default: the calibration of --teleop-id for HAND, else the "
        "simulated-operator default",
    )
    p.add_argument(
        "--teleop-id",
        metavar="NAME",
        help="teleoperator id whose calibration (lerobot-calibrate) provides the retargeter",
    )
    p.add_argument(
        "--operator-palm-m",
        type=float,
        metavar="M",
        help="the operator's palm length in metres (default: the one recorded with the dataset, glove.palm_m)",
    )
    p.add_argument(
        "--side",
        choices=("left", "right"),
        help="in a two-handed recording (anydexrt_bi_manus), the side to rewrite; HAND is then taken for that side",
    )
    p.add_argument("--repo-id", help="repo id of the new dataset (default: the source's, suffixed with the hand)")
    p.add_argument("--out", required=True, metavar="ROOT2", help="root folder of the new dataset (must not exist)")
    p.add_argument(
        "--repair-glove",
        action="store_true",
        help="hold non-finite or out-of-range glove samples at the episode's last good one "
        "(default: refuse the dataset)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.datasets.reretarget import reretarget_dataset

    result = reretarget_dataset(
        args.dataset,
        args.hand,
        args.out,
        args.artifact,
        args.teleop_id,
        args.repo_id,
        operator_palm_m=args.operator_palm_m,
        repair_glove=args.repair_glove,
        side=args.side,
    )
    print(f"re-retargeted {result.episodes} episodes ({result.frames} frames) to {result.hand}: {result.root}")
    return 0
