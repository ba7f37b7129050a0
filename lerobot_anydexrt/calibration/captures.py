"""What a calibration session captured, and how a calibration folder stores it.

The flow writes these captures, and re-training and the report read them back, so they live apart from all three.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.human.anchors import AnchorSet, load_anchors, save_anchors
from lerobot_anydexrt.human.data import HumanData, load_human, save_human


@dataclass(frozen=True)
class Captures:
    """What the operator produced: exploration samples (train / held out), anchor captures, contact data."""

    human: HumanData
    human_holdout: HumanData
    anchors: AnchorSet  # the captured K0 poses per digit and type (P1)
    contact: HumanData  # labels (N, 4) per PINCH_PAIRS
    contact_holdout: HumanData


def save_captures(folder: Path, captures: Captures) -> None:
    """Write the captured data into a (staging) calibration folder."""
    save_human(folder / store.HUMAN_FILE, captures.human)
    save_human(folder / store.HUMAN_HOLDOUT_FILE, captures.human_holdout)
    save_human(folder / store.CONTACT_FILE, captures.contact)
    save_human(folder / store.CONTACT_HOLDOUT_FILE, captures.contact_holdout)
    save_anchors(folder / store.ANCHORS_FILE, captures.anchors)


def load_captures(folder: str | Path) -> Captures:
    """The captured data of a calibration folder (for re-training and the report)."""
    folder = Path(folder)
    store.read_meta(folder)
    return Captures(
        human=load_human(folder / store.HUMAN_FILE),
        human_holdout=load_human(folder / store.HUMAN_HOLDOUT_FILE),
        anchors=load_anchors(folder / store.ANCHORS_FILE),
        contact=load_human(folder / store.CONTACT_FILE),
        contact_holdout=load_human(folder / store.CONTACT_HOLDOUT_FILE),
    )
