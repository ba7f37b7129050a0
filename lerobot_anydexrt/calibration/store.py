"""Where a calibration lives and how it is replaced without ever leaving a half-written one behind.

A teleoperator id's calibration is the folder `{calibration_dir}/{id}.anydexrt/` beside LeRobot's own
calibration files. It is deliberately *not* `{id}.json`: LeRobot's base constructor loads that name as a
dict of `MotorCalibration`s and fails on any other schema (LeRobot 0.6.1 `Teleoperator.__init__`). Inside the folder:

    calibration.json   what was captured, when, with which settings (`META_FILE`)
    human.npz          the free-exploration samples used for training (`human.data` format)
    human_holdout.npz  the last part of each finger's exploration, held out for the report's LMC / GMC
    anchors.npz        the captured human anchor poses (P1, `human.anchors` format)
    contact.npz        labelled pinch / near-miss / open-hand captures for the contact classifier
    contact_holdout.npz  the last repeat of each contact capture, held out for the report's ROC
    <hand>/            one trained retargeter artifact per robot hand (`Retargeter.save`)
    report/<hand>/     the calibration report of that hand's retargeter (Markdown + PNG)

Replacement is staged: everything is written into a sibling `*.partial` folder, and only when it is
complete is the old folder moved aside and the new one renamed into place (two renames on the same file
system, a few microseconds apart). A crash between them leaves `*.previous`, which `recover` moves back.
An aborted or failed calibration only ever deletes its own staging folder.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.versioned_json import read_versioned_json

SUFFIX = ".anydexrt"
META_FILE = "calibration.json"
HUMAN_FILE = "human.npz"
HUMAN_HOLDOUT_FILE = "human_holdout.npz"
ANCHORS_FILE = "anchors.npz"
CONTACT_FILE = "contact.npz"
CONTACT_HOLDOUT_FILE = "contact_holdout.npz"
REPORT_DIR = "report"
FORMAT = "anydexrt-calibration"
FORMAT_VERSION = 1
_PARTIAL = ".partial"
_PREVIOUS = ".previous"


class CalibrationError(AnyDexRTError):
    """A calibration is missing, incomplete, aborted or cannot be written."""


def default_calibration_dir() -> Path:
    """LeRobot's calibration directory of the `anydexrt_manus` teleoperator (honours HF_LEROBOT_CALIBRATION)."""
    from lerobot.utils.constants import HF_LEROBOT_CALIBRATION, TELEOPERATORS

    return Path(HF_LEROBOT_CALIBRATION) / TELEOPERATORS / "anydexrt_manus"


def calibration_folder(calibration_dir: str | Path, teleop_id: str | None) -> Path:
    """The folder holding the calibration of `teleop_id` (None: the `default` id, as LeRobot names it)."""
    name = teleop_id or "default"
    if not name or any(c in name for c in "/\\") or name.startswith("."):
        raise CalibrationError(
            f"The teleoperator id {name!r} cannot name a calibration folder; use letters, digits, '-' or '_'."
        )
    return Path(calibration_dir).expanduser() / f"{name}{SUFFIX}"


def artifact_dir(folder: str | Path, hand: str) -> Path:
    """The retargeter artifact for `hand` (a built-in name or a spec path) inside a calibration folder."""
    return Path(folder) / Path(hand).stem


def _sibling(path: Path, suffix: str) -> Path:
    return path.with_name(path.name + suffix)


def recover(final: str | Path) -> None:
    """Undo a replacement interrupted between its two renames, and drop stale staging folders."""
    final = Path(final)
    previous = _sibling(final, _PREVIOUS)
    if previous.exists():
        if final.exists():
            shutil.rmtree(previous, ignore_errors=True)
        else:
            os.rename(previous, final)
    shutil.rmtree(_sibling(final, _PARTIAL), ignore_errors=True)


@contextmanager
def staged_folder(final: str | Path) -> Iterator[Path]:
    """Yield an empty staging folder; on normal exit it replaces `final`, on any exception it is deleted.

    `final` (and any previous content of it) is untouched until the `with` body has finished.
    """
    final = Path(final)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        recover(final)
        staging = _sibling(final, _PARTIAL)
        staging.mkdir()
    except OSError as exc:
        raise CalibrationError(f"Cannot write a calibration under {final.parent}: {exc.strerror or exc}.") from None
    try:
        yield staging
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    previous = _sibling(final, _PREVIOUS)
    try:
        if final.exists():
            os.rename(final, previous)
        os.rename(staging, final)
    except OSError as exc:
        recover(final)
        raise CalibrationError(f"Cannot put the new calibration in place at {final}: {exc.strerror or exc}.") from None
    shutil.rmtree(previous, ignore_errors=True)


def write_meta(folder: str | Path, meta: dict[str, Any]) -> None:
    """Write `calibration.json` (format fields added)."""
    full = {"format": FORMAT, "format_version": FORMAT_VERSION, **meta}
    (Path(folder) / META_FILE).write_text(json.dumps(full, indent=2, sort_keys=True))


def read_meta(folder: str | Path) -> dict[str, Any]:
    """The validated `calibration.json` of a calibration folder."""
    folder = Path(folder)
    recover(folder)
    path = folder / META_FILE
    if not path.is_file():
        raise CalibrationError(
            f"No calibration at {folder}; run `lerobot-calibrate --teleop.type=anydexrt_manus --teleop.id=NAME` first."
        )
    meta = read_versioned_json(
        path, FORMAT, FORMAT_VERSION, "calibration file", "recalibrate with lerobot-calibrate", CalibrationError
    )
    return meta


def resolve_folder(name_or_path: str | Path, calibration_dir: str | Path | None = None) -> Path:
    """A calibration folder from a teleoperator id (looked up in the calibration directory) or a path."""
    path = Path(name_or_path).expanduser()
    looks_like_path = len(path.parts) > 1 or path.name.endswith(SUFFIX)
    if looks_like_path or (path / META_FILE).is_file() or _sibling(path, _PREVIOUS).exists():
        return path
    return calibration_folder(calibration_dir or default_calibration_dir(), str(name_or_path))
