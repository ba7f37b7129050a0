import numpy as np
import pytest

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.arm.mock import HOME_Q, MockArm
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.mock import MockHand

HOME = np.array([0.55, 0.0, 0.35, 0.0, 0.0, 1.0, 0.0])


def test_mock_arm_follows_targets_at_the_velocity_limit(clock):
    arm = MockArm(HOME, max_linear_vel=0.2, max_angular_vel=1.0, clock=clock)
    arm.connect()
    state = arm.read()
    assert np.allclose(state.tcp, HOME) and np.allclose(state.q, HOME_Q)
    target = HOME.copy()
    target[0] += 0.5
    arm.send(target)
    clock.advance(0.1)
    assert arm.read().tcp[0] == pytest.approx(HOME[0] + 0.02)
    clock.advance(10.0)
    reached = arm.read()
    assert np.allclose(reached.tcp, target)
    assert not np.allclose(reached.q, HOME_Q)  # the joint model moves with the TCP


def test_mock_arm_stops_where_it_is_on_close(clock):
    arm = MockArm(HOME, max_linear_vel=0.1, max_angular_vel=1.0, clock=clock)
    arm.connect()
    target = HOME.copy()
    target[2] += 0.3
    arm.send(target)
    clock.advance(0.5)
    arm.close()
    arm.close()  # idempotent
    with pytest.raises(HardwareError, match="connect"):
        arm.read()
    arm.connect()
    assert np.allclose(arm.read().tcp, HOME)


def test_mock_hand_first_order_follow_and_limits(clock):
    hand = MockHand(np.zeros(2), np.ones(2), np.array([0.5, 0.5]), time_constant_s=0.1, clock=clock)
    hand.connect()
    hand.send(np.array([2.0, 0.0]))  # first joint beyond its limit
    clock.advance(0.1)
    q = hand.read()
    assert q[0] == pytest.approx(0.5 + 0.5 * (1 - np.exp(-1)))
    clock.advance(5.0)
    assert np.allclose(hand.read(), [1.0, 0.0])
    hand.close()
    assert not hand.enabled
    with pytest.raises(HardwareError):
        hand.send(np.zeros(2))
