"""Joint roles from the tip Jacobian: flexion / abduction joints per finger, signs, order, coupling, overrides."""

from __future__ import annotations

import copy

import pytest

from lerobot_anydexrt.errors import HandSpecError
from lerobot_anydexrt.hands import load_hand

from .conftest import TOY_SPEC, TOY_URDF


def _names(hand, indices):
    return [hand.joint_names[i] for i in indices]


@pytest.mark.parametrize(
    ("hand_name", "finger", "flexion", "abduction"),
    [
        (
            "wuji",
            "index",
            ["right_finger2_joint1", "right_finger2_joint3", "right_finger2_joint4"],
            ["right_finger2_joint2"],
        ),
        ("shadow", "index", ["FFJ3", "FFJ2", "FFJ1"], ["FFJ4"]),
        ("shadow", "pinky", ["LFJ5", "LFJ3", "LFJ2", "LFJ1"], ["LFJ4"]),
        # LEAP's abduction joint "0" sits after the MCP joint "1" in the chain; order follows the chain.
        ("leap", "index", ["1", "2", "3"], ["0"]),
        # Allegro's joint_0.0 lies along the straight finger: it abducts only once the finger bends.
        ("allegro", "index", ["joint_1.0", "joint_2.0", "joint_3.0"], ["joint_0.0"]),
        ("allegro", "thumb", ["joint_14.0", "joint_15.0"], ["joint_12.0", "joint_13.0"]),
        ("inspire", "index", ["index_proximal_joint"], []),
        ("ability", "thumb", ["thumb_q2"], ["thumb_q1"]),
        ("xhand", "index", ["right_hand_index_joint1", "right_hand_index_joint2"], ["right_hand_index_bend_joint"]),
    ],
)
def test_roles_match_the_hands_anatomy(hands, hand_name, finger, flexion, abduction):
    hand = hands[hand_name]
    roles = hand.roles[finger]
    assert _names(hand, roles.flexion) == flexion
    assert _names(hand, roles.abduction) == abduction
    assert roles.flexion_sign == (1,) * len(flexion)  # every built-in hand flexes toward positive angles


def test_flexing_moves_non_thumb_tips_toward_the_palm(hands):
    for hand in hands.values():
        q0 = hand.neutral_q()
        base = hand.fingertips(q0)
        for f, finger in enumerate(hand.fingers[1:], start=1):
            for joint, sign in zip(hand.roles[finger].flexion, hand.roles[finger].flexion_sign):
                q = q0.copy()
                q[joint] += sign * 0.05
                assert hand.fingertips(q)[f, 0] > base[f, 0], (hand.name, hand.joint_names[joint])


def test_dip_is_coupled_to_pip_only_where_both_are_independent(hands):
    assert _names(hands["wuji"], hands["wuji"].roles["index"].coupling[:2]) == [
        "right_finger2_joint3",
        "right_finger2_joint4",
    ]
    assert hands["leap"].roles["ring"].coupling[2] == pytest.approx(2 / 3)
    assert hands["xhand"].roles["index"].coupling is None  # only MCP and PIP
    assert hands["inspire"].roles["index"].coupling is None  # DIP follows by <mimic>
    assert all(hand.roles["thumb"].coupling is None for hand in hands.values())


def test_spec_overrides_replace_the_derived_roles(write_spec):
    spec = copy.deepcopy(TOY_SPEC)
    spec["fingers"]["index"].update(flexion_joints=["index_pip", "index_mcp"], abduction_joints=[], coupling=0.5)
    hand = load_hand(write_spec(spec, TOY_URDF))
    roles = hand.roles["index"]
    assert _names(hand, roles.flexion) == ["index_mcp", "index_pip"]  # put in proximal -> distal order
    assert roles.abduction == ()
    assert roles.coupling is None  # two flexion joints: nothing to couple
    spec["fingers"]["index"]["flexion_joints"] = ["index_abd", "index_mcp", "index_pip"]
    roles = load_hand(write_spec(spec, name="three.yaml")).roles["index"]
    assert _names(hand, roles.coupling[:2]) == ["index_mcp", "index_pip"] and roles.coupling[2] == 0.5


def test_override_naming_a_joint_of_another_finger_is_an_error(write_spec):
    spec = copy.deepcopy(TOY_SPEC)
    spec["fingers"]["index"]["flexion_joints"] = ["middle_mcp"]
    path = write_spec(spec, TOY_URDF)
    with pytest.raises(
        HandSpecError, match=r"fingers\.index\.flexion_joints names 'middle_mcp'.*index_abd, index_mcp, index_pip"
    ):
        load_hand(path)
