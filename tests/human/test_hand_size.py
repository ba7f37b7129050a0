"""The operator's palm length: the same in every pose, proportional to the hand, and refused when implausible."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.human.data import scaled
from lerobot_anydexrt.human.hand_size import is_plausible_palm, operator_palm_length, palm_length
from lerobot_anydexrt.human.operator import SimulatedOperator, uniform_poses
from lerobot_anydexrt.human.recording import record


def test_the_palm_reads_the_same_in_every_pose_and_scales_with_the_hand():
    op = SimulatedOperator.create(3)
    keypoints = op.skeleton.forward(uniform_poses(op, 200, np.random.default_rng(0)))
    lengths = palm_length(keypoints)
    assert lengths.shape == (200,) and np.ptp(lengths) < 1e-9 and 0.06 < lengths[0] < 0.12
    bigger = SimulatedOperator.create(3).skeleton.scaled(1.2).forward(uniform_poses(op, 5, np.random.default_rng(0)))
    assert palm_length(bigger)[0] == pytest.approx(1.2 * lengths[0])


def test_a_glove_recording_gives_one_robust_length_and_scaling_the_data_scales_it():
    data = record(SimulatedOperator.create(1), 300, seed=1).measured
    palm = operator_palm_length(data.keypoints)
    assert operator_palm_length(scaled(data, 0.9).keypoints) == pytest.approx(0.9 * palm)
    np.testing.assert_array_equal(scaled(data, 0.9).frames, data.frames)  # local frames do not change
    glitched = data.keypoints.copy()
    glitched[:10, 9] = 5.0  # ten broken frames do not move the median much
    assert operator_palm_length(glitched) == pytest.approx(palm, rel=0.02)


@pytest.mark.parametrize("factor", [1000.0, 0.1])
def test_keypoints_in_the_wrong_unit_are_refused(factor):
    data = record(SimulatedOperator.create(1), 20, seed=1).measured
    with pytest.raises(HumanDataError, match="metres"):
        operator_palm_length(data.keypoints * factor)


def test_fingertips_alone_have_no_palm():
    with pytest.raises(HumanDataError, match=r"\(\.\.\., 21, 3\)"):
        palm_length(np.zeros((4, 5, 3)))


@pytest.mark.parametrize(
    "value, plausible",
    [(0.09, True), (90, False), (0.009, False), (float("nan"), False), ("0.09", True), ("big", False), (None, False)],
)
def test_a_palm_length_is_plausible_only_as_a_number_of_metres(value, plausible):
    assert is_plausible_palm(value) is plausible
