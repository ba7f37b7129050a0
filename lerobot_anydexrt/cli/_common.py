"""What several subcommands read the same way: a hand and human data, optionally rotated about y."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.human.data import HumanData


DEVICES = ("cpu", "cuda")


def check_device(device: str) -> None:
    """A clear error before any work when `--device cuda` names a GPU this machine does not have."""
    import torch

    from lerobot_anydexrt.errors import AnyDexRTError

    if device == "cuda" and not torch.cuda.is_available():
        raise AnyDexRTError("--device cuda was given but no CUDA GPU is available here; use --device cpu.")


def add_artifact_arguments(parser: argparse.ArgumentParser, human_help: str) -> None:
    """`--artifact DIR`, `--human FILE` and `--rotate-y DEG`, shared by the commands that run an artifact."""
    parser.add_argument("--artifact", required=True, metavar="DIR", help="artifact directory written by `anydexrt train`")
    parser.add_argument("--human", required=True, metavar="FILE", help=human_help)
    parser.add_argument("--rotate-y", type=float, default=0.0, metavar="DEG", help="rotate the human data about y by DEG degrees first")


def load_human_rotated(path: str, rotate_y_deg: float) -> HumanData:
    """Human data from `path`, rotated about y by `rotate_y_deg` degrees (as a misaligned glove gives)."""
    from lerobot_anydexrt.human.data import load_human, rotate_y

    human = load_human(path)
    return rotate_y(human, rotate_y_deg) if rotate_y_deg else human


def load_inputs(hand: str, human: str, rotate_y_deg: float) -> tuple[HandModel, HumanData]:
    from lerobot_anydexrt.hands import load_hand

    return load_hand(hand), load_human_rotated(human, rotate_y_deg)
