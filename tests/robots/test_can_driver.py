"""The CAN driver against the simulated hand on python-can's virtual bus."""

import time

import can
import numpy as np
import pytest

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_driver import CanHand
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_sim import SimulatedCanHand

NAMES = ["j1", "j2", "j3"]
NODES = [11, 12, 13]
LOWER, UPPER = np.array([-1.0, 0.0, 0.0]), np.array([1.0, 1.5, 1.5])
START = np.array([0.1, 0.2, 0.3])


@pytest.fixture
def sim(channel):
    device = SimulatedCanHand(channel, NODES, LOWER, UPPER, START, time_constant_s=0.01)
    device.start()
    yield device
    device.close()


@pytest.fixture
def driver(channel, sim):
    hand = CanHand(lambda: can.Bus(interface="virtual", channel=channel), NAMES, NODES, timeout_s=0.2)
    yield hand
    hand.close()


def settle(driver, target, timeout=2.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        q = driver.read()
        if np.allclose(q, target, atol=1e-3):
            return q
        time.sleep(0.01)
    return driver.read()


def test_connect_enables_every_joint_without_moving_it(driver, sim):
    driver.connect()
    assert sim.enabled() == [True, True, True]
    assert np.allclose(driver.read(), START, atol=1e-6)


def test_move_and_read_back(driver, sim):
    driver.connect()
    target = np.array([-0.5, 1.0, 0.7])
    driver.send(target)
    assert np.allclose(settle(driver, target), target, atol=1e-3)
    assert np.allclose(sim.positions(), target, atol=1e-3)


def test_close_disables_every_joint_and_is_idempotent(driver, sim):
    driver.connect()
    driver.close()
    assert sim.enabled() == [False, False, False]
    driver.close()
    with pytest.raises(HardwareError, match="not connected"):
        driver.read()


def test_silent_device_times_out_on_connect(driver, sim):
    sim.set_silent(True)
    started = time.monotonic()
    with pytest.raises(
        HardwareError, match=r"node 11 \(j1\) did not answer the statusword request 3 times within 200 ms"
    ):
        driver.connect()
    assert time.monotonic() - started < 1.0
    with pytest.raises(HardwareError, match="Could not disable 3 CAN joint"):
        driver.close()  # tells the operator to cut the power, and still releases the bus


def test_device_falling_silent_times_out_the_read(driver, sim):
    driver.connect()
    sim.set_silent(True)
    with pytest.raises(HardwareError, match=r"nodes \[11, 12, 13\] did not answer 3 SYNCs .* 3 rounds in a row"):
        for _ in range(3):  # two missed rounds report the last positions, the third is the fault
            driver.read()
    sim.set_silent(False)
    driver.close()
    assert sim.enabled() == [False, False, False]


def test_error_frame_is_a_fault(driver, sim):
    driver.connect()
    sim.send_error_frame()
    time.sleep(0.05)
    with pytest.raises(HardwareError, match="error frame"):
        driver.send(np.zeros(3))


def test_joint_fault_emergency_is_reported_with_its_code(driver, sim):
    driver.connect()
    sim.inject_fault(12, 0x2310)
    with pytest.raises(HardwareError, match=r"j2 \(node 12\).*0x2310"):
        for _ in range(50):
            driver.read()
            time.sleep(0.01)


def test_connect_refuses_a_joint_already_in_fault(driver, sim):
    sim.inject_fault(13, 0x5530)
    time.sleep(0.05)
    with pytest.raises(HardwareError, match="0x5530"):
        driver.connect()


def test_nan_target_raises_before_any_frame_is_sent(driver, sim):
    driver.connect()
    before = driver.read()
    with pytest.raises(ValueError):
        driver.send(np.array([0.9, np.nan, 0.9]))
    time.sleep(0.05)
    assert np.allclose(driver.read(), before, atol=1e-6)


def test_unopenable_bus_is_a_hardware_error():
    def broken():
        raise can.CanInterfaceNotImplementedError("no such interface")

    with pytest.raises(HardwareError, match="can_interface"):
        CanHand(broken, NAMES, NODES, timeout_s=0.1).connect()


def test_node_count_must_match_joints():
    with pytest.raises(HardwareError, match="one node id per joint"):
        CanHand(lambda: None, NAMES, NODES[:2], timeout_s=0.1)


@pytest.fixture
def lossy_driver(channel, sim):
    hand = CanHand(lambda: can.Bus(interface="virtual", channel=channel), NAMES, NODES, timeout_s=0.05, retries=2)
    yield hand
    hand.close()


def test_one_lost_reply_is_not_a_fault(lossy_driver, sim):
    sim.drop_replies(1)
    lossy_driver.connect()  # its first statusword answer is lost
    assert sim.enabled() == [True, True, True] and lossy_driver.lost_replies == 1
    sim.drop_replies(2)  # two TPDOs of one SYNC round
    assert np.allclose(lossy_driver.read(), START, atol=1e-6) and lossy_driver.lost_replies == 3


def test_random_reply_loss_does_not_end_the_session(lossy_driver, sim):
    lossy_driver.connect()
    sim.set_reply_loss(0.05, seed=1)
    target = np.array([0.4, 0.5, 0.6])
    for _ in range(100):
        lossy_driver.send(target)
        q = lossy_driver.read()
    assert np.allclose(q, target, atol=1e-2) and sim.replies_dropped > 0
    assert 0 < lossy_driver.lost_replies <= sim.replies_dropped  # a re-sent SYNC is answered by every joint


def test_a_missed_round_reports_the_last_position_and_retries_plus_one_in_a_row_are_a_fault(lossy_driver, sim):
    lossy_driver.connect()
    sim.drop_replies(3 * 3 * len(NODES))  # every node's TPDO of 3 SYNCs, 3 rounds in a row
    for _ in range(2):
        assert np.allclose(lossy_driver.read(), START, atol=1e-6)  # held: the last position reported
    with pytest.raises(HardwareError, match="did not answer 3 SYNCs .* 3 rounds in a row"):
        lossy_driver.read()
    sim.drop_replies(0)


def test_a_lost_disable_reply_is_asked_again_and_every_joint_ends_disabled(lossy_driver, sim):
    lossy_driver.connect()
    sim.drop_replies(1)
    lossy_driver.close()
    assert sim.enabled() == [False, False, False] and lossy_driver.lost_replies == 1
