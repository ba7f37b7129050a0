"""`sides`: a left hand mirrored into the right-hand convention, and the side each device claims."""

import gc

import numpy as np
import pytest

from lerobot_anydexrt import sides
from lerobot_anydexrt.errors import SideError
from lerobot_anydexrt.human.data import frames_from_keypoints
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.recording import record


@pytest.fixture(scope="module")
def right_data():
    return record(SimulatedOperator.create(0, 0), 40, seed=0, glove="ideal", progress=None).measured


def test_a_left_glove_is_the_mirror_image_and_comes_back_exactly(right_data):
    left = sides.mirrored(right_data)
    assert sides.data_side(left) == "left" and sides.data_side(right_data) == "right"
    np.testing.assert_allclose(left.fingertips[..., 1], -right_data.fingertips[..., 1])
    np.testing.assert_allclose(left.fingertips[..., [0, 2]], right_data.fingertips[..., [0, 2]])
    # The left hand's frames follow the frame rule on its own keypoints, so a left file is self-consistent.
    np.testing.assert_allclose(left.frames, frames_from_keypoints(left.keypoints.astype(float)), atol=1e-6)
    back = sides.to_shared_convention(left)
    assert sides.data_side(back) == "right"
    np.testing.assert_allclose(back.fingertips, right_data.fingertips, atol=1e-7)
    np.testing.assert_allclose(back.frames, right_data.frames, atol=1e-5)
    assert sides.to_shared_convention(right_data) is right_data


def test_mirrored_frames_without_keypoints_stay_rotations(right_data):
    frames = sides.mirror_frames(right_data.frames.astype(float))
    np.testing.assert_allclose(np.linalg.det(frames), 1.0, atol=1e-5)
    np.testing.assert_allclose(sides.mirror_frames(frames), right_data.frames, atol=1e-6)


def test_anchors_mirror_with_their_side():
    from lerobot_anydexrt.human.anchors import human_anchors

    op = SimulatedOperator.create(0, 0)
    anchors = human_anchors(op, np.random.default_rng(0))
    left = sides.mirrored_anchors(anchors)
    assert left.meta["side"] == "left"
    back = sides.anchors_to_shared_convention(left)
    for kind, tips in anchors.hand_tips.items():
        np.testing.assert_allclose(back.hand_tips[kind], tips)


class Device:
    pass


def test_a_teleop_and_robot_of_different_sides_are_refused_with_one_sentence():
    robot, teleop = Device(), Device()
    sides.claim("robot", "left", robot, "--robot.side")
    with pytest.raises(SideError, match=r"teleop serves the right hand \(--teleop.side\) but the robot the left"):
        sides.claim("teleop", "right", teleop, "--teleop.side")
    sides.claim("teleop", "left", teleop, "--teleop.side")  # the same side is fine


def test_a_two_handed_device_against_a_one_handed_one_is_refused():
    robot = Device()
    sides.claim("robot", "right", robot, "--robot.side")
    with pytest.raises(SideError, match="both hands"):
        sides.claim("teleop", "both", Device(), "--teleop.type=anydexrt_bi_manus")


def test_released_gone_and_composed_devices_claim_nothing():
    robot = Device()
    sides.claim("robot", "left", robot, "--robot.side")
    sides.release(robot)
    sides.claim("teleop", "right", Device(), "--teleop.side")  # released: no conflict
    gone = Device()
    sides.claim("robot", "left", gone, "--robot.side")
    del gone
    gc.collect()
    sides.claim("teleop", "right", Device(), "--teleop.side")  # collected: no conflict
    sides.claim("robot", "right", Device(), "--robot.side")
    with sides.composing():
        sides.claim("teleop", "left", Device(), "--teleop.side")  # a part of a pair claims nothing


def test_a_side_that_is_no_side_is_named():
    with pytest.raises(SideError, match="--teleop.side='up' is not a hand side"):
        sides.check_side("up", "--teleop.side")
