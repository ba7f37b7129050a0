import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.human.anchors import human_anchors
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.retarget.glove_alignment import glove_rotation


@pytest.fixture(scope="module")
def anchors():
    op = SimulatedOperator.create(2)
    return human_anchors(op, np.random.default_rng(2), measure=SimulatedGlove(op, seed=2).keypoints)


def angle_deg(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(Rotation.from_matrix(a @ b.T).magnitude()))


def test_an_aligned_glove_reads_as_a_small_turn(anchors):
    assert angle_deg(glove_rotation(anchors), np.eye(3)) < 15.0  # another operator's hand, same mounting


@pytest.mark.parametrize(("axis", "degrees"), [("y", 90.0), ("y", -90.0), ("x", 45.0), ("z", 30.0)])
def test_a_turned_glove_is_recovered(anchors, axis, degrees):
    turn = Rotation.from_euler(axis, degrees, degrees=True).as_matrix()
    estimate = glove_rotation(anchors.rotated(Rotation.from_matrix(turn)))
    assert angle_deg(estimate, turn @ glove_rotation(anchors)) < 1e-6  # equivariant
    assert angle_deg(estimate, turn) < 15.0
