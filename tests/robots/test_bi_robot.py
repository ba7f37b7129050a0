"""`anydexrt_bi_flexiv_wuji`: two one-armed robots, `left_` / `right_` keys, a fault stops its own side."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import HardwareError, SideError
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.robots.anydexrt_bi_flexiv_wuji import AnyDexRTBiFlexivWuji, AnyDexRTBiFlexivWujiConfig
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWujiConfig, features

from .test_robot import FailingSend, action


@pytest.fixture
def pair(tmp_path):
    robot = AnyDexRTBiFlexivWuji(AnyDexRTBiFlexivWujiConfig(id="pair", calibration_dir=tmp_path))
    robot.connect()
    yield robot
    robot.disconnect()


def both(robot):
    out = {f"left_{k}": v for k, v in action(robot.left_arm).items()}
    out.update({f"right_{k}": v for k, v in action(robot.right_arm).items()})
    return out


def test_each_side_has_its_own_hand_model_and_prefixed_keys(pair):
    left, right = load_hand("wuji_left"), load_hand("wuji")
    assert pair.left_arm.hand_model.name == "wuji_left" and pair.right_arm.hand_model.name == "wuji"
    assert list(pair.action_features) == [f"left_{k}" for k in features.action_features(left)] + [
        f"right_{k}" for k in features.action_features(right)
    ]
    obs = pair.get_observation()
    assert list(obs) == list(pair.observation_features)
    assert (pair.left_arm.id, pair.right_arm.id) == ("pair_left", "pair_right")


def test_send_action_routes_each_side_and_returns_what_was_sent(pair):
    command = both(pair)
    command["left_ee.x.pos"] = 0.56
    sent = pair.send_action(command)
    assert set(sent) == {k for k in pair.action_features if k.endswith(".pos")}
    assert sent["left_ee.x.pos"] != sent["right_ee.x.pos"]


def test_a_fault_on_one_side_stops_that_side_and_the_other_still_gets_its_step(pair):
    pair.left_arm.arm = FailingSend(pair.left_arm.arm)
    before = pair.right_arm._last_time
    with pytest.raises(HardwareError, match="link lost"):
        pair.send_action(both(pair))
    assert not pair.left_arm.is_connected and pair.left_arm.arm.closed == 1
    assert pair.right_arm.is_connected and pair.right_arm._last_time >= before


def test_every_backend_of_the_one_armed_robot_per_side(tmp_path):
    config = AnyDexRTBiFlexivWujiConfig(
        id="p", calibration_dir=tmp_path, left=AnyDexRTFlexivWujiConfig(hand="can_sim", sim_camera=True)
    )
    robot = AnyDexRTBiFlexivWuji(config)
    assert config.left.side == "left" and "left_sim" in robot.observation_features
    robot.connect()
    try:
        sent = robot.send_action(both(robot))
        assert np.isfinite(list(sent.values())).all()
    finally:
        robot.disconnect()


def test_a_one_handed_teleop_with_a_two_armed_robot_is_refused(tmp_path):
    from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig

    robot = AnyDexRTBiFlexivWuji(AnyDexRTBiFlexivWujiConfig(id="pair", calibration_dir=tmp_path))
    with pytest.raises(SideError, match="teleop serves the right hand .* but the robot both hands"):
        AnyDexRTManus(AnyDexRTManusConfig(calibration_dir=tmp_path))
    del robot
