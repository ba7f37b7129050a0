"""One robot class, every built-in hand, on the mock and the CAN backend (simulated device)."""

import time

import numpy as np
import pytest

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig, features
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_sim import SimulatedCanHand

HANDS = ["inspire", "ability", "xhand", "wuji", "allegro", "leap", "shadow"]


@pytest.mark.parametrize("backend", ["mock", "can"])
@pytest.mark.parametrize("hand_kind", HANDS)
def test_robot_drives_each_hand(tmp_path, channel, hand_kind, backend):
    config = AnyDexRTFlexivWujiConfig(
        id="t",
        calibration_dir=tmp_path,
        hand=backend,
        hand_kind=hand_kind,
        can_interface="virtual",
        can_channel=channel,
        can_timeout_s=0.5,
    )
    robot = AnyDexRTFlexivWuji(config)
    model = robot.hand_model
    keys = features.hand_action_keys(model)
    assert len(keys) == len(model.joint_names) and set(keys) <= set(robot.action_features)
    lower, upper = np.asarray(model.lower), np.asarray(model.upper)
    device = None
    if backend == "can":
        nodes = list(range(1, len(keys) + 1))
        device = SimulatedCanHand(channel, nodes, lower, upper, model.neutral_q(), time_constant_s=0.01)
        device.start()
    try:
        robot.connect()
        obs = robot.get_observation()
        assert set(obs) == set(robot.observation_features)
        target = lower + 0.3 * (upper - lower)
        act = {k: obs[k] for k in features.arm_action_keys()} | dict(zip(keys, target, strict=True))
        sent = robot.send_action(act)
        for _ in range(400):  # the robot's joint velocity limit spreads the move over several steps
            q = np.array([robot.get_observation()[k] for k in keys])
            if np.allclose(q, target, rtol=0.0, atol=1e-3):  # the tolerance the assert below checks
                break
            sent = robot.send_action(act)
            time.sleep(0.005)
        assert [sent[k] for k in keys] == pytest.approx(target)
        assert q == pytest.approx(target, abs=1e-3)
    finally:
        robot.disconnect()
        if device is not None:
            assert not any(device.enabled())
            device.close()


def test_can_sim_starts_its_own_simulated_device_and_stops_it(tmp_path):
    """`--robot.hand=can_sim`: no device to start by hand; the driver's frames reach the simulated hand."""
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="t", calibration_dir=tmp_path, hand="can_sim"))
    keys = features.hand_action_keys(robot.hand_model)
    robot.connect()
    device = robot.hand.device
    assert device is not None and device.is_alive() and all(device.enabled())
    target = np.asarray(robot.hand_model.neutral_q()) + 0.05
    action = dict(zip(features.action_keys(robot.hand_model), robot.arm.read().tcp.tolist() + target.tolist()))
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        robot.send_action(action)
        observed = np.array([robot.get_observation()[k] for k in keys])
        if np.allclose(observed, np.clip(target, robot.hand_model.lower, robot.hand_model.upper), atol=2e-3):
            break
    np.testing.assert_allclose(device.positions(), observed, atol=1e-3)
    robot.disconnect()
    assert not device.is_alive() and not any(device.enabled()) and robot.hand.device is None
