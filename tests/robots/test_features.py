from types import SimpleNamespace

from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features

HAND = SimpleNamespace(joint_names=["right_finger1_joint1", "right_finger1_joint2", "0"])


def test_hand_keys_follow_model_joint_order():
    assert features.hand_action_keys(HAND) == [
        "hand.right_finger1_joint1.pos",
        "hand.right_finger1_joint2.pos",
        "hand.0.pos",
    ]


def test_arm_keys_use_flexiv_pose_order():
    assert features.arm_action_keys() == [f"arm.tcp.{a}" for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert features.arm_joint_keys() == [f"arm.joint{i}.pos" for i in range(1, 8)]


def test_echo_keys_hold_five_fingertips_a_tracker_pose_and_the_palm():
    glove = features.glove_keys()
    assert len(glove) == 15
    assert glove[:3] == ["glove.thumb.x", "glove.thumb.y", "glove.thumb.z"]
    assert {key.split(".")[1] for key in glove} == set(FINGERS)
    assert features.tracker_keys() == [f"tracker.{a}" for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert features.echo_keys() == glove + features.tracker_keys() + ["glove.palm_m"]


def test_feature_dicts_are_flat_floats_and_unique():
    actions = features.action_features(HAND)
    observations = features.observation_features(HAND)
    assert list(actions) == features.arm_action_keys() + features.hand_action_keys(HAND)
    assert len(observations) == 7 + 7 + 3 + 15 + 7 + 1 == len(features.observation_keys(HAND))
    assert set(actions) <= set(observations)
    assert set(features.echo_keys()) <= set(observations)
    assert set(actions.values()) == set(observations.values()) == {float}
