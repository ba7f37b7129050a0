"""The `anydexrt_flexiv_wuji` robot on its mock backends (and on fake SDKs for the shutdown order)."""

import json
import sys

import numpy as np
import pytest
from lerobot.robots.config import RobotConfig
from lerobot.robots.utils import make_robot_from_config
from lerobot.utils.errors import DeviceNotConnectedError

from lerobot_anydexrt.errors import AnyDexRTError, HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig, features

from .fakes import fake_flexivrdk, fake_wujihandpy

HOME = [0.55, 0.0, 0.35, 0.0, 0.0, 1.0, 0.0]


def make(tmp_path, **overrides) -> AnyDexRTFlexivWuji:
    return AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="t", calibration_dir=tmp_path, **overrides))


def use_clock(robot, clock):
    """Drive the robot's limiter and its mock devices from one test clock."""
    robot._clock = robot.arm._clock = robot.hand._clock = clock


def action(robot, tcp=HOME, q=None, **extra):
    q = robot.hand_model.neutral_q() if q is None else q
    values = dict(zip(features.arm_action_keys(), tcp, strict=True))
    values.update(zip(features.hand_action_keys(robot.hand_model), np.asarray(q, dtype=float), strict=True))
    values.update(extra)
    return values


@pytest.fixture
def robot(tmp_path, clock):
    robot = make(tmp_path)
    use_clock(robot, clock)
    robot.connect()
    yield robot
    robot.disconnect()


def test_registered_under_its_name_and_built_by_lerobot(tmp_path):
    assert RobotConfig.get_choice_class("anydexrt_flexiv_wuji") is AnyDexRTFlexivWujiConfig
    config = AnyDexRTFlexivWujiConfig(id="t", calibration_dir=tmp_path)
    assert isinstance(make_robot_from_config(config), AnyDexRTFlexivWuji)


def test_features_without_cameras(tmp_path):
    robot = make(tmp_path)
    assert robot.cameras == {}
    assert robot.action_features == features.action_features(robot.hand_model)
    assert len(robot.action_features) == 7 + 20 + 23 and len(robot.observation_features) == 7 + 7 + 20
    assert robot.observation_features == features.observation_features(robot.hand_model)


def test_sim_camera_renders_the_measured_state_as_an_image_feature(tmp_path, clock):
    robot = make(tmp_path, sim_camera=True, sim_camera_height=24, sim_camera_width=54, max_hand_joint_vel=1e3)
    use_clock(robot, clock)
    assert robot.observation_features["sim"] == (24, 54, 3)
    robot.connect()
    try:
        first = robot.get_observation()["sim"]
        assert first.shape == (24, 54, 3) and first.dtype == np.uint8
        clock.advance(0.1)
        robot.send_action(action(robot, q=robot.hand_model.upper))
        clock.advance(1.0)  # the mock hand settles on its targets
        moved = robot.get_observation()["sim"]
        hand_columns = moved[:, : 54 * 20 // 23, 1]  # green channel of the 20 hand-joint bars
        assert (hand_columns == 255).mean() > 0.9 and (moved != first).any()
    finally:
        robot.disconnect()


def test_a_foreign_calibration_file_does_not_break_the_constructor(tmp_path):
    (tmp_path / "t.json").write_text(json.dumps({"anchors": [[0.1, 0.2]], "version": 1}))
    assert make(tmp_path).is_calibrated


def test_observation_has_every_key(robot):
    obs = robot.get_observation()
    assert set(obs) == set(robot.observation_features)
    assert all(isinstance(v, float) for v in obs.values())
    assert [obs[k] for k in features.arm_action_keys()] == pytest.approx(HOME)


def test_send_action_clamps_joints_and_limits_tcp_speed(robot, clock):
    upper = np.asarray(robot.hand_model.upper)
    far = list(HOME)
    far[0] += 0.5  # 0.5 m away: 20 steps at 0.25 m/s and 0.1 s per step
    clock.advance(0.1)
    sent = robot.send_action(action(robot, tcp=far, q=upper + 1.0))
    step = robot.config.max_hand_joint_vel * 0.1
    neutral = robot.hand_model.neutral_q()
    expected = np.minimum(upper, neutral + step)  # inside the limits, at most one step from the last command
    assert [sent[k] for k in features.hand_action_keys(robot.hand_model)] == pytest.approx(expected)
    assert sent["ee.x.pos"] == pytest.approx(HOME[0] + 0.025)
    clock.advance(5.0)  # a stalled loop is limited as if only max_step_dt_s had passed
    assert robot.send_action(action(robot, tcp=far))["ee.x.pos"] == pytest.approx(HOME[0] + 0.05)
    outside = list(HOME)
    outside[2] = -1.0
    for _ in range(100):
        clock.advance(0.1)
        sent = robot.send_action(action(robot, tcp=outside))
    assert sent["ee.z.pos"] == pytest.approx(robot.config.workspace_min[2])


def test_nan_and_inf_never_reach_the_devices(robot, clock, caplog):
    clock.advance(0.1)
    good = robot.send_action(action(robot))
    bad = action(robot, tcp=[np.nan, 0.0, 0.35, 0.0, 0.0, 1.0, np.inf])
    bad["hand.right_finger2_joint1.pos"] = np.nan
    clock.advance(0.1)
    sent = robot.send_action(bad)
    assert all(np.isfinite(v) for v in sent.values())
    assert sent["ee.x.pos"] == good["ee.x.pos"] and sent["ee.qz.pos"] == pytest.approx(good["ee.qz.pos"])
    assert sent["hand.right_finger2_joint1.pos"] == good["hand.right_finger2_joint1.pos"]
    clock.advance(0.1)
    robot.send_action(bad)
    assert robot.faults.count("action.nonfinite") == 2
    warnings = [r for r in caplog.records if "action.nonfinite" in r.getMessage()]
    assert len(warnings) == 1 and "further ones are only counted" in warnings[0].getMessage()


def test_missing_keys_are_refused_and_nothing_is_sent(robot, clock):
    far = list(HOME)
    far[1] = 0.3
    incomplete = action(robot, tcp=far)
    del incomplete["hand.right_finger5_joint4.pos"]
    with pytest.raises(AnyDexRTError, match="right_finger5_joint4"):
        robot.send_action(incomplete)
    clock.advance(1.0)
    assert robot.get_observation()["ee.y.pos"] == pytest.approx(0.0)
    with pytest.raises(AnyDexRTError, match="numbers"):
        robot.send_action(action(robot, tcp=["x"] * 7))


def test_max_relative_target_caps_hand_steps_around_the_measured_pose(tmp_path, clock):
    robot = make(tmp_path, max_relative_target=0.05)
    use_clock(robot, clock)
    robot.connect()
    clock.advance(0.1)
    measured = np.array([robot.get_observation()[k] for k in features.hand_action_keys(robot.hand_model)])
    sent = robot.send_action(action(robot, q=np.asarray(robot.hand_model.upper)))
    q = np.array([sent[k] for k in features.hand_action_keys(robot.hand_model)])
    assert np.all(np.abs(q - measured) <= 0.05 + 1e-12) and np.any(q != measured)
    robot.disconnect()


def test_operator_data_are_action_features_the_robot_does_not_send_or_observe(robot):
    operator = {key: 0.01 * i for i, key in enumerate(features.operator_keys())}
    assert set(operator) <= set(robot.action_features) and not set(operator) & set(robot.observation_features)
    sent = robot.send_action(action(robot, **operator))
    assert list(sent) == features.action_keys(robot.hand_model)
    assert not set(operator) & set(robot.get_observation())


class FailingSend:
    """Wraps an arm backend; its `send` raises like a dropped network link."""

    def __init__(self, arm):
        self.arm, self.closed = arm, 0

    def connect(self):
        self.arm.connect()

    def read(self):
        return self.arm.read()

    def send(self, pose):
        raise HardwareError("link lost")

    def close(self):
        self.closed += 1
        self.arm.close()


def test_a_device_fault_stops_the_arm_disables_the_hand_and_disconnects(robot):
    robot.arm = FailingSend(robot.arm)
    with pytest.raises(HardwareError, match="link lost"):
        robot.send_action(action(robot))
    assert robot.arm.closed == 1 and not robot.hand.enabled and not robot.is_connected
    assert robot.faults.count("hardware") == 1
    with pytest.raises(DeviceNotConnectedError):
        robot.send_action(action(robot))
    robot.disconnect()  # idempotent after the fault
    assert robot.arm.closed == 2


def test_failed_connect_leaves_everything_closed(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls))
    monkeypatch.setitem(sys.modules, "wujihandpy", fake_wujihandpy(calls, fail_on="write_joint_enabled"))
    robot = make(tmp_path, arm="flexiv", robot_sn="Rizon4-1", hand="wuji")
    with pytest.raises(HardwareError, match="enable the joints"):
        robot.connect()
    assert ("Stop",) in calls and calls[-1] == ("write_joint_enabled", False)
    assert not robot.is_connected


def test_disconnect_stops_the_arm_before_disabling_the_hand(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls))
    monkeypatch.setitem(sys.modules, "wujihandpy", fake_wujihandpy(calls))
    robot = make(tmp_path, arm="flexiv", robot_sn="Rizon4-1", hand="wuji")
    robot.connect()
    robot.send_action(action(robot, tcp=[0.5, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0]))
    robot.disconnect()
    robot.disconnect()
    tail = [c[0] for c in calls[-3:]]
    assert tail == ["Stop", "controller.__exit__", "write_joint_enabled"] and calls[-1][1] is False


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"arm": "ur5"}, "--robot.arm"),
        ({"hand": "serial"}, "--robot.hand"),
        ({"arm": "flexiv"}, "robot_sn"),
        ({"hand": "wuji", "hand_kind": "leap"}, "hand_kind=wuji"),
        ({"workspace_min": [1.0, 0.0, 0.0]}, "below workspace_max"),
        ({"max_tcp_linear_vel": 0.0}, "max_tcp_linear_vel must be positive"),
        ({"can_node_ids": [1, 1]}, "distinct"),
        ({"sim_camera_width": 4}, "sim_camera"),
    ],
)
def test_bad_settings_are_explained(overrides, message):
    with pytest.raises(AnyDexRTError, match=message):
        AnyDexRTFlexivWujiConfig(**overrides)


def test_a_lower_to_upper_limit_action_moves_a_hand_joint_at_most_one_steps_limit(tmp_path, clock):
    """Replay or a policy bypasses the teleoperator: the robot rate-limits the hand itself, by default."""
    robot = make(tmp_path)
    use_clock(robot, clock)
    robot.connect()
    keys = features.hand_action_keys(robot.hand_model)
    lower, upper = np.asarray(robot.hand_model.lower), np.asarray(robot.hand_model.upper)
    previous = np.array(list(robot.send_action(action(robot, q=lower)).values())[7:])
    for target in (lower, upper, lower, upper):  # 2 rad steps asked for, every tick
        clock.advance(1 / 30)
        sent = robot.send_action(action(robot, q=target))
        q = np.array([sent[k] for k in keys])
        step = np.abs(q - previous)
        assert np.max(step) <= robot.config.max_hand_joint_vel / 30 + 1e-9 and np.max(step) > 0
        previous = q
    clock.advance(10.0)  # a stalled loop does not allow a jump either
    sent = robot.send_action(action(robot, q=lower))
    step = np.abs(np.array([sent[k] for k in keys]) - previous)
    assert np.max(step) <= robot.config.max_hand_joint_vel * robot.config.max_step_dt_s + 1e-9
    robot.disconnect()
