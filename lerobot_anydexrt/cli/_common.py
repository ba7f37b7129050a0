"""What several subcommands read the same way: a hand and human data, optionally rotated about y."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.human.data import HumanData


def load_human_rotated(path: str, rotate_y_deg: float) -> HumanData:
    """Human data from `path`, rotated about y by `rotate_y_deg` degrees (as a misaligned glove gives)."""
    from lerobot_anydexrt.human.data import load_human, rotate_y

    human = load_human(path)
    return rotate_y(human, rotate_y_deg) if rotate_y_deg else human


def load_inputs(hand: str, human: str, rotate_y_deg: float) -> tuple[HandModel, HumanData]:
    from lerobot_anydexrt.hands import load_hand

    return load_hand(hand), load_human_rotated(human, rotate_y_deg)
