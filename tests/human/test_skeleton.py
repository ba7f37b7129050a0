"""The parametric hand: neutral geometry, rigid segments, Jacobians, and a cross-check against MyoHand."""

import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.frames import MEDIAPIPE_TIPS, frames_from_keypoints, palm_normal_from_keypoints
from lerobot_anydexrt.human.skeleton import JOINT_NAMES, HandSkeleton
from tests.conftest import SHARED

MYOHAND = json.loads((SHARED / "human" / "myohand_skeleton.json").read_text())
MYO_MIDDLE_TIP_M = 0.174  # wrist to middle fingertip at MyoHand's neutral pose
MYO_DIGITS = ("thumb", "index", "middle", "ring", "little")


def myohand_tips(digit: str, q: np.ndarray) -> np.ndarray:
    """MyoHand fingertip (N, 3) for joint angles (N, 4): bodies posed in their parent, hinges in order."""
    rot, pos = np.eye(3), np.zeros(3)
    rot, pos = np.broadcast_to(rot, (len(q), 3, 3)), np.broadcast_to(pos, (len(q), 3))
    k = 0
    for body in MYOHAND["fingers"][digit]["chain"]:
        pos = pos + rot @ np.array(body["pos"])
        rot = rot @ np.array(body["rot"])
        for joint in body["joints"]:
            rot = rot @ Rotation.from_rotvec(np.outer(q[:, k], joint["axis"])).as_matrix()
            k += 1
    return pos + rot @ np.array(MYOHAND["fingers"][digit]["tip"])


def myohand_ranges(digit: str) -> np.ndarray:
    return np.array([j["range"] for body in MYOHAND["fingers"][digit]["chain"] for j in body["joints"]])


def test_neutral_hand_follows_the_frame_convention():
    sk = HandSkeleton.from_anthropometry()
    kp = sk.forward(sk.neutral_q())
    np.testing.assert_allclose(kp[12], [0, 0, sk.hand_length], atol=1e-9)  # hand length is wrist -> middle tip
    tips = kp[list(MEDIAPIPE_TIPS)]
    assert tips[0, 1] > tips[1, 1] > tips[2, 1] > tips[3, 1] > tips[4, 1]  # thumb side is +y
    assert palm_normal_from_keypoints(kp) @ [1, 0, 0] > 0.95
    frames = frames_from_keypoints(kp)
    np.testing.assert_allclose(frames.swapaxes(-1, -2) @ frames, np.broadcast_to(np.eye(3), (5, 3, 3)), atol=1e-9)
    assert (frames[1:, 2, 0] > 0.98).all()  # straight fingers point +z
    assert (frames[1:, 0, 2] > 0.95).all()  # their palmar axis is the palm normal


def test_joint_directions():
    sk = HandSkeleton.from_anthropometry()
    tip = lambda q: sk.forward(q)[8]  # noqa: E731  index tip
    q = sk.neutral_q()
    flexed, abducted = q.copy(), q.copy()
    flexed[1, 1:] = [0.6, 0.6, 0.4]
    abducted[1, 0] = 0.3
    assert tip(flexed)[0] > tip(q)[0] + 0.03  # flexion curls toward the palm (+x)
    assert tip(abducted)[1] > tip(q)[1] + 0.02  # abduction is positive toward the thumb
    thumb = q.copy()
    thumb[0, 0] = 0.6
    assert sk.forward(thumb)[4, 1] < sk.forward(q)[4, 1] - 0.02  # CMC flexion goes across the palm


def test_segments_are_rigid_and_scale_is_linear():
    sk = HandSkeleton.from_anthropometry(1.1)
    q = np.random.default_rng(0).uniform(sk.lower, sk.upper, (50, 5, 4))
    kp = sk.forward(q)
    digits = kp[:, 1:].reshape(50, 5, 4, 3)
    np.testing.assert_allclose(
        np.linalg.norm(np.diff(digits, axis=2), axis=-1), np.broadcast_to(sk.segment_lengths, (50, 5, 3)), atol=1e-12
    )
    np.testing.assert_allclose(sk.scaled(0.5).forward(q), 0.5 * kp, atol=1e-12)
    np.testing.assert_allclose(sk.forward(q.reshape(50, len(JOINT_NAMES))), kp)
    assert sk.forward(q.reshape(5, 10, 5, 4)).shape == (5, 10, 21, 3)


def test_chain_gives_true_jacobians():
    sk = HandSkeleton.from_anthropometry()
    q = np.random.default_rng(1).uniform(sk.lower, sk.upper)
    chain, h = sk.chain(q), 1e-7
    for digit in range(5):
        for joint in range(4):
            moved = q.copy()
            moved[digit, joint] += h
            after = sk.chain(moved)
            tip = 4 + 4 * digit
            lever = chain.keypoints[tip] - chain.joint_origins[digit, joint]
            np.testing.assert_allclose(
                (after.keypoints[tip] - chain.keypoints[tip]) / h,
                np.cross(chain.joint_axes[digit, joint], lever),
                atol=1e-5,
            )
            np.testing.assert_allclose(
                (after.pads[digit] - chain.pads[digit]) / h,
                np.cross(chain.joint_axes[digit, joint], chain.pads[digit]),
                atol=1e-5,
            )


def test_myohand_reference_reproduces_its_hand_length():
    assert np.linalg.norm(myohand_tips("middle", np.zeros((1, 4)))[0]) == pytest.approx(MYO_MIDDLE_TIP_M, abs=1e-3)


@pytest.mark.parametrize("digit", range(5))
def test_fingertip_workspace_matches_myohand(digit):
    """At MyoHand's size the tip workspace (per-axis min, max, mean) agrees within 15 mm for the fingers,
    sampled on MyoHand's (narrower) finger ranges, and neutral finger tips within 20 mm (MyoHand's zero
    pose is slightly curled); the thumb's workspace within 35 mm on each hand's own ranges (MyoHand's
    thumb axes and ranges are unreliable, notes/human-hand.md)."""
    sk = HandSkeleton.from_anthropometry(MYO_MIDDLE_TIP_M / HandSkeleton.from_anthropometry().hand_length)
    rng = np.random.default_rng(digit)
    n = 4000
    myo_range = myohand_ranges(MYO_DIGITS[digit])
    myo = myohand_tips(MYO_DIGITS[digit], rng.uniform(myo_range[:, 0], myo_range[:, 1], (n, 4)))
    if digit == 0:
        lower, upper, tol = sk.lower[0], sk.upper[0], 0.035
    else:  # MyoHand: abduction +-15 deg, flexions 0-90 deg
        lower, upper, tol = np.deg2rad([-15, 0, 0, 0]), np.deg2rad([15, 90, 90, 90]), 0.015
        neutral = sk.forward(sk.neutral_q())[4 + 4 * digit]
        np.testing.assert_allclose(neutral, myohand_tips(MYO_DIGITS[digit], np.zeros((1, 4)))[0], atol=0.02)
    q = np.zeros((n, 5, 4))
    q[:, digit] = rng.uniform(lower, upper, (n, 4))
    ours = sk.forward(q)[:, 4 + 4 * digit]
    for stat in (np.min, np.max, np.mean):
        np.testing.assert_allclose(stat(ours, axis=0), stat(myo, axis=0), atol=tol, err_msg=stat.__name__)
