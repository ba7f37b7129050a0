"""Hand sides: Wuji's own left hand, a left hand mirrored from a right spec, and the side a setting selects."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import HandSpecError, SideError
from lerobot_anydexrt.hands import hand_for_side, load_hand
from lerobot_anydexrt.hands.spec import HandSpec

# Wuji's left hand counts these abduction joints the other way round from the mirror image of its right one
# (measured by benchmarks/bench_left.py, docs/bench-left.md).
WUJI_LEFT_FLIPPED = [f"left_finger{f}_joint2" for f in (2, 3, 4, 5)]


def test_wuji_left_is_the_right_hand_in_the_shared_convention():
    right, left = load_hand("wuji"), load_hand("wuji_left")
    assert left.spec.side == left.spec.urdf_side == "left" and not left.spec.mirrors_urdf
    assert left.joint_names[0].startswith("left_") and left.dof == right.dof
    q = np.random.default_rng(0).uniform(left.lower, left.upper, (500, left.dof))
    signs = np.where([n in WUJI_LEFT_FLIPPED for n in left.joint_names], -1.0, 1.0)
    tips_l, frames_l = left.forward(q)
    tips_r, frames_r = right.forward(q * signs)
    assert np.abs(tips_l - tips_r).max() < 1e-4  # 0.1 mm
    assert np.abs(frames_l - frames_r).max() < 0.05  # near-straight digits amplify the 0.01 mm
    assert left.fingertips(left.neutral_q())[0, 1] > 0.05  # thumb toward +y, as for a right hand


def test_a_mirrored_left_hand_is_its_right_hand_in_the_convention():
    right, left = load_hand("leap"), load_hand("leap_left")
    assert left.spec.side == "left" and left.spec.urdf_side == "right" and left.spec.mirrors_urdf
    q = np.random.default_rng(1).uniform(right.lower, right.upper, (100, right.dof))
    np.testing.assert_allclose(left.fingertips(q), right.fingertips(q), atol=1e-9)
    assert left.spec.fingerprint() != right.spec.fingerprint()  # own caches


def test_hand_for_side_picks_the_left_model_and_refuses_the_other_side():
    assert hand_for_side("wuji", "left", "--teleop.side") == "wuji_left"
    assert hand_for_side("wuji", "right", "--teleop.side") == "wuji"
    assert hand_for_side("allegro", "left", "--robot.side") == "allegro_left"
    with pytest.raises(SideError, match="--robot.side is right, hand wuji_left is left"):
        hand_for_side("wuji_left", "right", "--robot.side")


def test_a_spec_side_that_is_no_side_is_named(tmp_path):
    with pytest.raises(HandSpecError, match="`side` must be right or left"):
        HandSpec.from_dict(
            {"name": "h", "side": "up", "urdf": "h.urdf", "root_link": "p", "fingers": {}}, tmp_path / "h.yaml"
        )


def test_hands_check_shows_the_side():
    from lerobot_anydexrt.hands.check import check_hand

    text = check_hand(load_hand("leap_left")).format()
    assert (
        text.startswith("hand leap_left: 16 actuated joints")
        and "ring, left hand" in text
        and "a right hand, mirrored" in text
    )


def test_builtin_hands_of_one_side():
    from lerobot_anydexrt.hands import builtin_hands

    assert "wuji_left" in builtin_hands() and "wuji_left" not in builtin_hands("right")
    assert builtin_hands("left") == ("wuji_left",)
