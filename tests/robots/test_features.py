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
    assert features.arm_action_keys() == [f"ee.{a}.pos" for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert features.arm_joint_keys() == [f"arm.joint{i}.pos" for i in range(1, 8)]


def test_operator_keys_hold_five_fingertips_a_tracker_pose_and_the_palm():
    glove = features.glove_keys()
    assert len(glove) == 15
    assert glove[:3] == ["glove.thumb.x", "glove.thumb.y", "glove.thumb.z"]
    assert {key.split(".")[1] for key in glove} == set(FINGERS)
    assert features.tracker_keys() == [f"tracker.{a}" for a in ("x", "y", "z", "qw", "qx", "qy", "qz")]
    assert features.operator_keys() == glove + features.tracker_keys() + ["glove.palm_m"]


def test_feature_dicts_are_flat_floats_and_unique():
    actions = features.action_features(HAND)
    observations = features.observation_features(HAND)
    commands = features.arm_action_keys() + features.hand_action_keys(HAND)
    assert list(actions) == commands + features.operator_keys()
    assert list(observations) == features.arm_joint_keys() + commands == features.observation_keys(HAND)
    assert set(actions.values()) == set(observations.values()) == {float}


def test_lerobot_rollout_keeps_the_state_and_the_command_and_drops_the_operator_data():
    """lerobot-rollout builds a policy's state and action from the keys ending in .pos / .vel only."""
    kept = lambda keys: [k for k in keys if k.endswith((".pos", ".vel"))]  # noqa: E731
    assert kept(features.observation_keys(HAND)) == features.observation_keys(HAND)
    assert kept(features.action_features(HAND)) == features.action_keys(HAND)
