"""`anydexrt recover`: restore the finished episodes of a recording whose lerobot-record was killed."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "recover",
        help="restore every finished episode of a LeRobotDataset whose recording was killed (SIGKILL, power loss)",
        description="Offline: rebuild the footers of ROOT's data files, read its finished episodes and write them "
        "as a complete LeRobotDataset with LeRobot's writer (the episode in progress is lost). By default the "
        "result replaces ROOT and the damaged folder is kept as ROOT.damaged; --out writes it elsewhere.",
    )
    p.add_argument("--dataset", required=True, metavar="ROOT", help="root folder of the killed recording")
    p.add_argument("--out", metavar="ROOT2", help="write the recovered dataset here instead (must not exist)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.datasets.recover import recover_dataset

    r = recover_dataset(args.dataset, args.out)
    kept = f"; the damaged folder is kept as {r.damaged}" if r.damaged else ""
    print(f"recovered {r.episodes} finished episodes ({r.frames} frames) into {r.root}{kept}")
    return 0
