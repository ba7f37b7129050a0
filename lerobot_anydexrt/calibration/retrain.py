"""Training a retargeter from a calibration's captures, for the calibrated hand or any other one.

The captures describe the operator, not the robot: the same exploration samples, anchors and contact
captures train a retargeter for another robot hand, or with other settings, without a new session
(`anydexrt train --from-calibration NAME --hand H`). `retarget.training.train` does the rest: the mapper
learns from the exploration samples, the contact classifier from the labelled contact captures, and the
anchors are interpolated (P2) and paired with the hand's own robot anchors (P3).
"""

from __future__ import annotations

from pathlib import Path

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.anchors import check_spans
from lerobot_anydexrt.calibration.captures import Captures, load_captures
from lerobot_anydexrt.calibration.report import write_report
from lerobot_anydexrt.calibration.settings import CalibrationSettings
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.hands.model import HandModel
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.training import TrainConfig, train


def train_from_captures(
    hand: HandModel, captures: Captures, settings: CalibrationSettings, config: TrainConfig | None = None
) -> Retargeter:
    """A runtime retargeter for `hand` trained on the captures (progress bar while training)."""
    check_spans(captures.anchors)
    trained = train(
        hand, captures.human, captures.anchors, config or settings.train_config(), contact_data=captures.contact
    )
    return Retargeter.from_trained(trained, hand)


def load_calibration(
    name_or_path: str | Path, calibration_dir: str | Path | None = None
) -> tuple[Path, Captures, CalibrationSettings]:
    """A stored calibration (by teleoperator id or folder): its folder, captures and settings."""
    folder = store.resolve_folder(name_or_path, calibration_dir)
    meta = store.read_meta(folder)
    return folder, load_captures(folder), CalibrationSettings.from_meta(meta)


def retrain_calibration(
    name_or_path: str | Path,
    hand_ref: str,
    config: TrainConfig | None = None,
    out: str | Path | None = None,
    calibration_dir: str | Path | None = None,
) -> Path:
    """Train `hand_ref` from a stored calibration; written to `out`, or by default stored in the calibration
    (where the teleoperator looks) with its report, replacing a previous artifact for that hand only once
    the new one is complete."""
    folder, captures, settings = load_calibration(name_or_path, calibration_dir)
    hand = load_hand(hand_ref)
    retargeter = train_from_captures(hand, captures, settings, config)
    if out is not None:
        return retargeter.save(out)
    target = store.artifact_dir(folder, hand_ref)
    with store.staged_folder(target) as staging:
        retargeter.save(staging)
    if settings.report:
        print(f"calibration report: {write_report(folder, hand_ref, retargeter, captures)}")
    return target
