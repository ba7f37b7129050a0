"""`anydexrt_bi_manus`: two one-handed teleoperators, `left_` / `right_` keys, one safety pipeline per hand."""

import time

import numpy as np
import pytest

from lerobot_anydexrt import sides
from lerobot_anydexrt.errors import SideError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features
from lerobot_anydexrt.teleoperators.anydexrt_bi_manus import AnyDexRTBiManus, AnyDexRTBiManusConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig, TeleopConfigError
from lerobot_anydexrt.teleoperators.anydexrt_manus.safety import State

from .test_teleop import TIPS, ScriptedGlove, StubHand, StubRetargeter


def side_config(side: str, **overrides) -> AnyDexRTManusConfig:
    safety = SafetyConfig(engage_delay_s=0.0, smoothing_alpha=1.0, hold_after_s=0.05, stop_after_s=10.0)
    return AnyDexRTManusConfig(side=side, glove="sim", tracker="none", safety=safety, **overrides)


@pytest.fixture
def pair(tmp_path):
    config = AnyDexRTBiManusConfig(
        id="pair",
        calibration_dir=tmp_path,
        left=side_config("left"),
        right=side_config("right"),
        default_retargeter=True,
    )
    teleop = AnyDexRTBiManus(config)
    for hand in (teleop.left, teleop.right):
        hand.hand, hand.retargeter = StubHand(), StubRetargeter()
    teleop.connect()
    for hand in (teleop.left, teleop.right):
        hand.glove = ScriptedGlove()
    yield teleop
    teleop.disconnect()


def test_keys_are_each_hands_own_prefixed_and_ids_name_the_side(pair):
    one = features.action_keys(StubHand()) + features.operator_keys()
    assert list(pair.action_features) == [f"left_{k}" for k in one] + [f"right_{k}" for k in one]
    assert (pair.left.id, pair.right.id) == ("pair_left", "pair_right")
    assert (pair.left.side, pair.right.side) == ("left", "right")


def test_a_stale_glove_holds_its_own_hand_only(pair):
    for k in range(5):
        pair.left.glove.put(TIPS, k)
        pair.right.glove.put(TIPS, k)
        pair.get_action()
        time.sleep(0.002)
    assert pair.left.state is pair.right.state is State.ENGAGED
    moved = TIPS * 1.3
    for k in range(5, 10):  # the left glove stops (its last frame grows old), the right one moves on
        pair.left.glove.put(TIPS, 4, age=0.2)
        pair.right.glove.put(moved, k)
        action = pair.get_action()
        time.sleep(0.002)
    assert pair.left.state is State.HOLDING and pair.right.state is State.ENGAGED
    left_q = [action[f"left_{k}"] for k in features.hand_action_keys(StubHand())]
    right_q = [action[f"right_{k}"] for k in features.hand_action_keys(StubHand())]
    assert not np.allclose(left_q, right_q)  # the right hand followed its glove, the left one held


def test_a_part_gets_the_side_of_its_place():
    config = AnyDexRTBiManusConfig(left=AnyDexRTManusConfig(glove_preset="ideal"))
    assert config.left.side == "left" and config.left.hand_name == "wuji_left"


def test_two_live_gloves_on_one_port_are_refused():
    with pytest.raises(TeleopConfigError, match="give --teleop.left.live_port another port"):
        AnyDexRTBiManusConfig(left=AnyDexRTManusConfig(glove="live"), right=AnyDexRTManusConfig(glove="live"))


def test_a_two_handed_teleop_with_a_one_handed_robot_is_refused(tmp_path):
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig
    from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import TeleopConfigError

    teleop_config = AnyDexRTBiManusConfig(id="pair", calibration_dir=tmp_path, default_retargeter=True)
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="r", calibration_dir=tmp_path))
    with pytest.raises(TeleopConfigError, match="teleop serves both hands but the robot the right hand"):
        AnyDexRTBiManusConfig(id="pair", calibration_dir=tmp_path, default_retargeter=True)
    with pytest.raises(SideError, match="teleop serves both hands .* but the robot the right hand"):
        AnyDexRTBiManus(teleop_config)  # configs built in the other order: the device refuses the pair
    del robot


def test_lerobot_calibrate_calibrates_each_hand_under_its_own_id(tmp_path, monkeypatch):
    """`lerobot-calibrate` connects without calibrating, then calls `calibrate()`: one guided calibration per
    hand, stored where the one-handed teleoperator of `<id>_<side>` finds it."""
    import lerobot_anydexrt.calibration.session as session

    calibrated = []
    monkeypatch.setattr(session, "calibrate_from_lerobot", lambda teleop: calibrated.append((teleop.id, teleop.side)))
    teleop = AnyDexRTBiManus(AnyDexRTBiManusConfig(id="alice", default_retargeter=True))
    for hand in (teleop.left, teleop.right):
        hand.hand, hand.load_retargeter = StubHand(), lambda: None
    teleop.connect(calibrate=False)
    try:
        teleop.calibrate()
    finally:
        teleop.disconnect()
    assert calibrated == [("alice_left", "left"), ("alice_right", "right")]
    sides.release(teleop)
    single = AnyDexRTManus(AnyDexRTManusConfig(id="alice_left", side="left", default_retargeter=True))
    assert single.calibration_dir == teleop.left.calibration_dir
