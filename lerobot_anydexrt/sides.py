"""Left and right hands in the one shared wrist-frame convention (`frames.py`), which is a right hand's.

A left hand is the mirror image of a right one in y (thumb toward -y), so everything left-handed is
reflected y -> -y where it enters the package: a left URDF's fingertips in `HandModel`, a left glove's
keypoints and fingertips in the teleoperator and in `to_shared_convention`. The mapper, contact
classifier and solver then never see a side; the joint values they return are the hand's own.

Reflecting points p -> M p (M = diag(1, -1, 1)) turns a fingertip local frame R built from a digit's
points into M R M (e1 and e3 reflect, e2 = e3 x e1 flips), still a rotation.
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np

from lerobot_anydexrt.errors import SideError

if TYPE_CHECKING:
    from lerobot_anydexrt.human.anchors import AnchorSet
    from lerobot_anydexrt.human.data import HumanData

SIDES: tuple[str, ...] = ("right", "left")
MIRROR_Y = np.diag([1.0, -1.0, 1.0])
_FLIP = np.array([1.0, -1.0, 1.0])


def check_side(side: str, where: str) -> str:
    """`side` when it is `right` or `left`, else a `SideError` naming the setting `where`."""
    if side not in SIDES:
        raise SideError(f"{where}={side!r} is not a hand side; use right or left.")
    return side


def mirror_points(points: np.ndarray) -> np.ndarray:
    """Points (..., 3) reflected y -> -y (left hand <-> right-hand convention)."""
    return np.asarray(points) * _FLIP


def mirror_frames(frames: np.ndarray) -> np.ndarray:
    """Local frames (..., 3, 3) of reflected points: M R M."""
    return np.asarray(frames) * _FLIP[:, None] * _FLIP[None, :]


def data_side(data: HumanData) -> str:
    """The hand a human recording is of (`meta["side"]`, right when unstated)."""
    return check_side(str(data.meta.get("side", "right")), "the human data's meta side")


def mirrored(data: HumanData) -> HumanData:
    """The same samples as the other hand's: points reflected, `meta["side"]` swapped, and frames rebuilt
    from the reflected keypoints by the frame rule (whose palm normal is a cross product, so it does not
    reflect as M R M), or M R M without keypoints."""
    from lerobot_anydexrt.human.data import frames_from_keypoints

    arrays = {
        key: mirror_frames(value) if key == "frames" else mirror_points(value) if value.ndim == 3 else value
        for key, value in data.arrays().items()
    }
    if "keypoints" in arrays:
        arrays["frames"] = frames_from_keypoints(arrays["keypoints"].astype(np.float64))
    other = "right" if data_side(data) == "left" else "left"
    return dataclasses.replace(data, **arrays, meta={**data.meta, "side": other})


def to_shared_convention(data: HumanData) -> HumanData:
    """A left glove's recording mirrored into the right-hand convention the retargeter is trained in."""
    return mirrored(data) if data_side(data) == "left" else data


def check_same_side(sides: dict[str, str]) -> None:
    """A `SideError` when the named parties (e.g. `{"--teleop.side": "left", "the artifact": "right"}`) differ."""
    if len(set(sides.values())) > 1:
        told = ", ".join(f"{who} is {side}" for who, side in sides.items())
        raise SideError(f"hand sides disagree ({told}); use one side everywhere (right or left).")


def mirrored_anchors(anchors: AnchorSet) -> AnchorSet:
    """Anchor poses of the other hand: every fingertip reflected, `meta["side"]` swapped."""
    from lerobot_anydexrt.human.anchors import AnchorSet

    side = check_side(str(anchors.meta.get("side", "right")), "the anchors' meta side")
    tips = {kind: mirror_points(value) for kind, value in anchors.hand_tips.items()}
    return AnchorSet(tips, dict(anchors.t), {**anchors.meta, "side": "right" if side == "left" else "left"})


def anchors_to_shared_convention(anchors: AnchorSet) -> AnchorSet:
    """A left hand's anchors mirrored into the right-hand convention."""
    return mirrored_anchors(anchors) if anchors.meta.get("side", "right") == "left" else anchors
