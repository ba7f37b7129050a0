"""`anydexrt` command line: one module per subcommand, each with `register(subparsers)`.

A subcommand module defines `register(subparsers)` that adds its parser and sets `func` to a handler
taking the parsed namespace. Heavy imports stay inside the handlers so `anydexrt --help` is quick.
Bad input raises `AnyDexRTError`; `main` prints its one-sentence message and exits with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

from lerobot_anydexrt.errors import AnyDexRTError

# torch's OpenMP threads spin-wait between calls, which makes small FK / MLP calls 3-10x slower on
# shared cores; set before torch is imported by any subcommand (a user's explicit setting wins).
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

# Subcommand modules under lerobot_anydexrt.cli, in the order `--help` lists them.
SUBCOMMANDS: tuple[str, ...] = (
    "demo",
    "hands",
    "operator",
    "train",
    "eval",
    "retarget",
    "report",
    "reretarget",
    "recover",
    "bench",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="anydexrt",
        description="Calibration-free dexterous-hand retargeting (AnyDexRT) for LeRobot teleoperation.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    subparsers.required = True
    for name in SUBCOMMANDS:
        importlib.import_module(f"lerobot_anydexrt.cli.{name}").register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except AnyDexRTError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
