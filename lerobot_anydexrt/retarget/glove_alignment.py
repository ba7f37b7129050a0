"""How the glove frame is turned against the hand, estimated from the operator's anchors.

The wrist-frame direction term of training (`losses.global_motion`) asks each mapped finger to move the
way the human finger moves in the hand. Through a glove mounted turned, the recorded directions are
turned too, and the term would teach the turn to the robot. The anchors carry it: they are the simulated
operator's anchor poses up to the operator's hand and the glove's mounting, so the rotation that best
carries the simulated operator's interpolated anchor tips onto the operator's (all digits and anchor
types, centred: `Rotation.align_vectors`) estimates the mounting. Equivariant: a glove turned by R
gives R times the aligned estimate.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.human.anchors import ANCHOR_TYPES, AnchorSet, human_anchors
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.operator import SimulatedOperator


@cache
def _reference_tips() -> np.ndarray:
    """The simulated operator's interpolated anchor tips (K, 3), measured through an aligned glove."""
    op = SimulatedOperator.create(0)
    anchors = human_anchors(op, np.random.default_rng(0), measure=SimulatedGlove(op, seed=0).keypoints)
    return _anchor_tips(anchors)


def _anchor_tips(anchors: AnchorSet) -> np.ndarray:
    dense = anchors.interpolated()
    return np.concatenate([dense.tips(kind).reshape(-1, 3) for kind in ANCHOR_TYPES])


def glove_rotation(anchors: AnchorSet) -> np.ndarray:
    """The glove frame's estimated rotation (3, 3): a direction d in the hand reads as `R @ d` in the data."""
    operator, reference = _anchor_tips(anchors), _reference_tips()
    rotation, _ = Rotation.align_vectors(operator - operator.mean(0), reference - reference.mean(0))
    return rotation.as_matrix()
