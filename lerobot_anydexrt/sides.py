"""Left and right hands in the one shared wrist-frame convention (`frames.py`), which is a right hand's.

A left hand is the mirror image of a right one in y (thumb toward -y), so everything left-handed is
reflected y -> -y where it enters the package: a left URDF's fingertips in `HandModel`, a left glove's
keypoints and fingertips in the teleoperator and in `to_shared_convention`. The mapper, contact
classifier and solver then never see a side; the joint values they return are the hand's own.

Reflecting points p -> M p (M = diag(1, -1, 1)) turns a fingertip local frame R built from a digit's
points into M R M (e1 and e3 reflect, e2 = e3 x e1 flips), still a rotation.
"""

from __future__ import annotations

import contextlib
import dataclasses
import weakref
from collections.abc import Iterator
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


# The side of the newest teleoperator and robot built in this process (weakly held): LeRobot's scripts
# build the robot and then the teleoperator before they create a dataset, so a mismatch between the two
# is refused before any folder is written.
_devices: dict[str, tuple[weakref.ref, str, str]] = {}
_ROLES = ("teleop", "robot")
_composing = 0  # > 0 while a two-handed device builds its one-handed parts: they claim nothing


@contextlib.contextmanager
def composing() -> Iterator[None]:
    """Build the one-handed parts of a two-handed device, which claims `both` itself."""
    global _composing
    _composing += 1
    try:
        yield
    finally:
        _composing -= 1


def in_composition() -> bool:
    """Whether a two-handed device is building its one-handed parts now."""
    return _composing > 0


def claim(role: str, side: str, device: object, setting: str) -> None:
    """Record that the `role` device just built serves `side` (`setting`: the flag that set it, `both` for
    a two-handed device); a `SideError` when the newest live device of the other role serves another side."""
    if _composing:
        return
    other = _ROLES[1 - _ROLES.index(role)]
    _devices[role] = (weakref.ref(device), side, setting)
    if other in _devices:
        ref, other_side, other_setting = _devices[other]
        if ref() is not None and other_side != side:
            raise SideError(
                f"the {role} serves {describe(side)} ({setting}) but the {other} {describe(other_side)} "
                f"({other_setting}); set both to the same side."
            )


def release(device: object) -> None:
    """Forget `device` (disconnected or gone)."""
    for role, (ref, _, _) in list(_devices.items()):
        if ref() is device:
            del _devices[role]


def describe(side: str) -> str:
    return "both hands" if side == "both" else f"the {side} hand"
