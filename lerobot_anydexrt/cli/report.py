"""`anydexrt report`: regenerate the calibration report of a calibration folder."""

from __future__ import annotations

import argparse


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report",
        help="regenerate the calibration report (figures + Markdown) of a calibration",
        description="Rewrite report/<hand>/report.md with its figures for every retargeter stored in the "
        "calibration DIR (a `{id}.anydexrt` folder written by lerobot-calibrate, or a teleoperator id).",
    )
    p.add_argument(
        "dir",
        metavar="DIR",
        help="calibration folder, or a teleoperator id to look up in LeRobot's calibration directory",
    )
    p.add_argument("--hand", help="only the retargeter of this hand (default: every hand in the calibration)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lerobot_anydexrt.calibration.report import write_reports

    for path in write_reports(args.dir, args.hand):
        print(f"calibration report: {path}")
    return 0
