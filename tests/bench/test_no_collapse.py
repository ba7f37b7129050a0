"""No compared method may collapse its map: a robot that barely moves scores high GMC in the right direction.

Every registered method is fitted at a small size on Allegro and its end-to-end fingertips on held-out
frames must span a real part of the robot's fingertip workspace (and so must its mapped tips, where it
has a mapper). A collapsed map (GeoRT's plain-MLP version: 0-1 mm) fails by two orders of magnitude.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from lerobot_anydexrt.bench import protocol
from lerobot_anydexrt.bench.geort_check import robot_extent_mm
from lerobot_anydexrt.bench.methods import METHODS, FitContext, method
from lerobot_anydexrt.bench.sizes import QUICK
from lerobot_anydexrt.metrics import end_to_end, respond_tips

SMALL = replace(QUICK, anydexrt_steps=60, geort_steps=150, geort_batch=256, geort_fk_epochs=2, geort_fk_samples=5000)
# A map that reaches less than this share of the robot's fingertip extent has collapsed; a human's free
# motion reaches most of it (AnyDexRT and GeoRT: 0.6-1.0 of it at full size, docs/bench-geort.md).
MIN_SHARE = 0.25


@pytest.fixture(scope="module")
def setting():
    from lerobot_anydexrt.hands import load_hand

    hand = load_hand("allegro")
    train = protocol.training_set(600, 200)
    test = protocol.size_matched(protocol.held_out_sets(1, 60, 10), train)[0]
    return hand, train, test.motion.fingertips, robot_extent_mm(hand)


def _extent_mm(tips: np.ndarray) -> float:
    return float(np.ptp(tips, axis=0).max(axis=-1).mean() * 1000)


@pytest.mark.parametrize("name", list(METHODS))
def test_the_method_moves_the_robot_across_its_workspace(name, setting):
    hand, train, human, workspace = setting
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        fitted = method(name).fit(hand, train, 0, SMALL, FitContext())
        tips = respond_tips(end_to_end(fitted.retarget, hand), human)
        mapped = None if fitted.map_fingertips is None else fitted.map_fingertips(human)
    finally:
        torch.set_num_threads(threads)
    assert _extent_mm(tips) > MIN_SHARE * workspace, (name, _extent_mm(tips), workspace)
    if mapped is not None:
        assert _extent_mm(mapped) > MIN_SHARE * workspace, (name, _extent_mm(mapped), workspace)
