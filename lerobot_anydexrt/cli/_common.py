"""What several subcommands read the same way: a hand and human data, optionally rotated about y, an
artifact matched to the data's hand size, the training device."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.human.data import HumanData
    from lerobot_anydexrt.retarget import Retargeter


DEVICES = ("cpu", "cuda")


def check_device(device: str) -> None:
    """A clear error before any work when `--device cuda` names a GPU this machine does not have."""
    import torch

    from lerobot_anydexrt.errors import AnyDexRTError

    if device == "cuda" and not torch.cuda.is_available():
        raise AnyDexRTError("--device cuda was given but no CUDA GPU is available here; use --device cpu.")


def add_artifact_arguments(parser: argparse.ArgumentParser, human_help: str) -> None:
    """`--artifact DIR`, `--human FILE` and `--rotate-y DEG`, shared by the commands that run an artifact."""
    parser.add_argument(
        "--artifact", required=True, metavar="DIR", help="artifact directory written by `anydexrt train`"
    )
    parser.add_argument("--human", required=True, metavar="FILE", help=human_help)
    parser.add_argument(
        "--rotate-y", type=float, default=0.0, metavar="DEG", help="rotate the human data about y by DEG degrees first"
    )
    parser.add_argument(
        "--no-size-match",
        action="store_true",
        help="use the hand as the glove measured it, not scaled to the training hand's palm length",
    )


def load_artifact_for(args: argparse.Namespace) -> tuple[Retargeter, HumanData]:
    """The artifact and the human data of `add_artifact_arguments`, the retargeter matched to the data's
    hand size (its palm length, when the data has keypoints and `--no-size-match` is not given)."""
    import sys

    from lerobot_anydexrt.human.hand_size import operator_palm_length
    from lerobot_anydexrt.retarget import Retargeter

    retargeter = Retargeter.load(args.artifact)
    human = load_human_rotated(args.human, args.rotate_y)
    if not args.no_size_match and human.keypoints is not None and retargeter.palm_length_m is not None:
        palm = operator_palm_length(human.keypoints)
        factor = retargeter.set_operator(palm)
        print(
            f"hand size: palm {1000 * palm:.1f} mm, training hand {1000 * retargeter.palm_length_m:.1f} mm: "
            f"scaled by {factor:.3f} (--no-size-match to keep it)",
            file=sys.stderr,
        )
    return retargeter, human


def load_human_rotated(path: str, rotate_y_deg: float) -> HumanData:
    """Human data from `path` in the shared convention (a left glove's mirrored), rotated about y by
    `rotate_y_deg` degrees (as a misaligned glove gives)."""
    from lerobot_anydexrt.human.data import load_human, rotate_y
    from lerobot_anydexrt.sides import to_shared_convention

    human = to_shared_convention(load_human(path))
    return rotate_y(human, rotate_y_deg) if rotate_y_deg else human


def load_inputs(hand: str, human: str, rotate_y_deg: float) -> tuple[HandModel, HumanData]:
    from lerobot_anydexrt.hands import load_hand

    return load_hand(hand), load_human_rotated(human, rotate_y_deg)
