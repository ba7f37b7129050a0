"""Pinch poses touch, non-pinch poses keep their distance, labels follow the true geometry."""

import numpy as np
import pytest

from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.pinch import (
    HARD_NEGATIVE_RANGE_M,
    NON_PINCH_MIN_M,
    TOUCH_TOLERANCE_M,
    batched_least_squares,
    far_poses,
    hard_negative_poses,
    pinch_labels,
    pinch_poses,
    pinch_set,
    thumb_finger_distances,
)

OP = SimulatedOperator.create(4)


def _in_range(q):
    return (q >= OP.skeleton.lower - 1e-9).all() and (q <= OP.skeleton.upper + 1e-9).all()


@pytest.mark.parametrize("finger", [1, 2, 3, 4])
def test_pinch_poses_touch_the_chosen_finger(finger):
    q = pinch_poses(OP, 12, np.random.default_rng(finger), fingers=(finger,))
    distances = thumb_finger_distances(OP.skeleton.forward(q))
    assert (distances[:, finger - 1] <= TOUCH_TOLERANCE_M).all()
    assert pinch_labels(OP.skeleton.forward(q))[:, finger - 1].all()
    assert _in_range(q)
    finger_q = q[:, finger]
    np.testing.assert_allclose(
        finger_q[:, 3], np.clip(OP.dip_pip_ratio * finger_q[:, 2], None, OP.skeleton.upper[finger, 3])
    )


def test_non_pinch_poses_keep_their_distance():
    rng = np.random.default_rng(0)
    hard = thumb_finger_distances(OP.skeleton.forward(hard_negative_poses(OP, 20, rng)))
    assert (hard >= HARD_NEGATIVE_RANGE_M[0]).all() and (hard.min(axis=1) <= HARD_NEGATIVE_RANGE_M[1]).all()
    far_q = far_poses(OP, 200, rng)
    assert (thumb_finger_distances(OP.skeleton.forward(far_q)) > NON_PINCH_MIN_M).all() and _in_range(far_q)


def test_pinch_set_labels_are_the_true_contacts():
    q, labels = pinch_set(OP, 40, np.random.default_rng(3), positive_fraction=0.5, hard_fraction=0.5)
    assert q.shape == (40, 5, 4) and labels.shape == (40, 4)
    np.testing.assert_array_equal(labels, pinch_labels(OP.skeleton.forward(q)))
    assert labels.any(axis=1).sum() == 20
    distances = thumb_finger_distances(OP.skeleton.forward(q))
    assert (distances[labels] <= TOUCH_TOLERANCE_M).all() and (
        distances[~labels.any(axis=1)] >= HARD_NEGATIVE_RANGE_M[0]
    ).all()


def test_batched_least_squares_solves_each_row_within_bounds():
    targets = np.array([[0.3, -0.2], [2.0, 0.5], [-3.0, 0.05]])
    lower, upper = np.full(2, -1.0), np.full(2, 1.0)

    def fun(x):
        return x**3 - targets, np.einsum("ij,jk->ijk", 3 * x**2, np.eye(2))

    x = batched_least_squares(fun, np.zeros((3, 2)) + 0.1, lower, upper, iterations=80)
    np.testing.assert_allclose(x, np.clip(np.cbrt(targets), lower, upper), atol=2e-3)


def test_held_moving_pinches_stay_closed_while_their_digits_move():
    from lerobot_anydexrt.human.pinch import CONTACT_DISTANCE_M, PINCH_MOTION_GAP_M, PINCH_MOTIONS, pinch_motion_poses

    op = SimulatedOperator.create(2)
    q, kind = pinch_motion_poses(op, 12, 3, np.random.default_rng(0))
    keypoints = op.skeleton.forward(q).reshape(12, 3, 21, 3)
    gap = thumb_finger_distances(keypoints).min(-1)  # (holds, keyframes): the held pair's gap
    assert gap.max() < CONTACT_DISTANCE_M  # every keyframe of a hold is a labelled pinch
    assert np.median(gap) <= PINCH_MOTION_GAP_M[1] + TOUCH_TOLERANCE_M
    tips = keypoints[:, :, [4, 8, 12, 16]]
    thumb_travel = np.linalg.norm(np.diff(tips[:, :, 0], axis=1), axis=-1).max(-1)
    kinds = np.array(list(PINCH_MOTIONS))[kind]
    moving = np.isin(kinds, ["roll", "slide", "thumb"])
    assert moving.any() and thumb_travel[moving].min() > 0.002  # the contact travels with the thumb
    still = kinds == "press"
    if still.any():
        assert np.median(thumb_travel[still]) < np.median(thumb_travel[moving])


def test_a_pinch_motion_recording_is_pinch_heavy_and_labelled_by_the_truth():
    from lerobot_anydexrt.human.pinch import CONTACT_DISTANCE_M
    from lerobot_anydexrt.human.recording import record

    reading = record(SimulatedOperator.create(3), 600, sampler="pinch_motion", seed=3)
    true_gap = np.linalg.norm(reading.true.fingertips[:, 1:] - reading.true.fingertips[:, :1], axis=-1)
    np.testing.assert_array_equal(reading.measured.labels, true_gap < CONTACT_DISTANCE_M)
    assert reading.measured.labels.any(-1).mean() > 0.3
    assert (~reading.measured.labels.any(-1)).mean() > 0.1  # it opens between holds
