"""`anydexrt training-copy`: the copy of a recording a policy trains on (operator echo out of observation.state)."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "training-copy",
        help="copy a recorded LeRobotDataset with the operator echo moved out of observation.state, for lerobot-train",
        description="Write ROOT as a new LeRobotDataset at ROOT2 in which observation.state holds the robot's slots "
        "only and the operator's raw glove, tracker and palm slots are the feature observation.operator (which "
        "ACT and diffusion do not read); statistics are recomputed, every other feature is copied.",
    )
    p.add_argument(
        "--dataset",
        required=True,
        metavar="ROOT",
        help="root folder of a dataset recorded with --teleop.type=anydexrt_manus",
    )
    p.add_argument("--repo-id", help="repo id of the copy (default: the source's, suffixed with _train)")
    p.add_argument("--out", required=True, metavar="ROOT2", help="root folder of the copy (must not exist)")
    p.add_argument(
        "--repair-glove",
        action="store_true",
        help="hold non-finite or out-of-range glove samples at the episode's last good one "
        "(default: refuse the dataset)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.datasets.training_copy import training_copy

    r = training_copy(args.dataset, args.out, args.repo_id, repair_glove=args.repair_glove)
    print(
        f"wrote {r.root}: {r.episodes} episodes, {r.frames} frames; observation.state {r.robot_slots} robot slots, "
        f"observation.operator {r.operator_slots} operator slots"
    )
    return 0
