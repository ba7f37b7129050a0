"""Flexiv and Wuji backends against fake SDK modules; missing-SDK messages."""

import sys

import numpy as np
import pytest

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.arm.flexiv import FlexivArm, MotionLimits
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.wuji import WujiHand, wuji_joint_index

from .fakes import fake_flexivrdk, fake_wujihandpy

LIMITS = MotionLimits(0.2, 0.8, 1.5, 4.0)
WUJI_JOINTS = [f"right_finger{f}_joint{j}" for f in range(1, 6) for j in range(1, 5)]


def flexiv_arm(clock=None, **kwargs):
    extra = {"sleep": lambda s: clock.advance(s), "clock": clock} if clock else {}
    return FlexivArm("Rizon4-123456", LIMITS, operational_timeout_s=1.0, clear_fault_timeout_s=7, **extra, **kwargs)


def names(calls):
    return [call[0] for call in calls]


def test_flexiv_start_up_sequence_stream_and_stop(monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls, fault=True))
    arm = flexiv_arm()
    arm.connect()
    assert calls == [
        ("Robot", "Rizon4-123456"),
        ("fault",),
        ("ClearFault", 7),
        ("Enable",),
        ("SwitchMode", "NRT_PRIMITIVE_EXECUTION"),
        ("ExecutePrimitive", "ZeroFTSensor", {}),
        ("SwitchMode", "NRT_CARTESIAN_MOTION_FORCE"),
    ]
    calls.clear()
    state = arm.read()
    assert state.q.shape == (7,) and state.tcp.tolist() == [0.5, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0]
    arm.send(np.array([0.5, 0.1, 0.4, 0.0, 0.0, 1.0, 0.0]))
    assert calls[-1] == (
        "SendCartesianMotionForce",
        [0.5, 0.1, 0.4, 0.0, 0.0, 1.0, 0.0],
        [0.0] * 6,
        ("max_angular_acc", 4.0),
        ("max_angular_vel", 0.8),
        ("max_linear_acc", 1.5),
        ("max_linear_vel", 0.2),
    )
    arm.close()
    arm.close()
    assert names(calls).count("Stop") == 1


def test_flexiv_fault_that_does_not_clear_is_refused(monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls, fault=True, clears=False))
    with pytest.raises(HardwareError, match="cannot be cleared"):
        flexiv_arm().connect()
    assert "Enable" not in names(calls)


def test_flexiv_waits_for_operational_with_a_timeout(monkeypatch, clock):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls, operational_after=10**9))
    with pytest.raises(HardwareError, match="did not become operational within 1 s"):
        flexiv_arm(clock).connect()
    assert "SwitchMode" not in names(calls)


def test_flexiv_sdk_exception_becomes_hardware_error(monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "flexivrdk", fake_flexivrdk(calls, fail_on="SendCartesianMotionForce"))
    arm = flexiv_arm()
    arm.connect()
    with pytest.raises(HardwareError, match="failed to send a Cartesian target.*RuntimeError"):
        arm.send(np.array([0.5, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0]))


def test_wuji_joint_index_maps_names_to_the_5x4_array():
    shuffled = WUJI_JOINTS[::-1]
    assert wuji_joint_index(shuffled).tolist() == list(range(19, -1, -1))
    with pytest.raises(Exception, match="hand_kind=wuji"):
        wuji_joint_index(["thumb_q1"])


def test_wuji_holds_the_present_pose_before_enabling_and_disables_last(monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "wujihandpy", fake_wujihandpy(calls))
    hand = WujiHand(WUJI_JOINTS, serial="WJ-1", cutoff_hz=5.0)
    hand.connect()
    assert names(calls) == [
        "Hand",
        "realtime_controller",
        "controller.__enter__",
        "set_joint_target_position",
        "write_joint_enabled",
    ]
    assert calls[0] == ("Hand", "WJ-1") and calls[1] == ("realtime_controller", True, 5.0)
    assert np.allclose(calls[3][1], np.arange(20).reshape(5, 4) * 0.01) and calls[4] == ("write_joint_enabled", True)
    assert np.allclose(hand.read(), np.arange(20) * 0.01)
    target = np.linspace(0.0, 1.0, 20)
    hand.send(target)
    sent = calls[-1][1]
    assert sent.shape == (5, 4) and np.allclose(sent.reshape(-1), target)
    hand.close()
    assert names(calls)[-2:] == ["controller.__exit__", "write_joint_enabled"] and calls[-1][1] is False


def test_wuji_disables_even_when_stopping_the_controller_fails(monkeypatch):
    calls = []
    monkeypatch.setitem(sys.modules, "wujihandpy", fake_wujihandpy(calls, fail_on="controller.__exit__"))
    hand = WujiHand(WUJI_JOINTS, serial=None, cutoff_hz=5.0)
    hand.connect()
    with pytest.raises(HardwareError, match="stop the realtime controller"):
        hand.close()
    assert calls[-1] == ("write_joint_enabled", False)
    hand.close()  # idempotent: nothing left to release


def test_wuji_refuses_joints_with_error_codes(monkeypatch):
    calls = []
    codes = np.zeros((5, 4), dtype=np.uint32)
    codes[1, 2] = 7
    monkeypatch.setitem(sys.modules, "wujihandpy", fake_wujihandpy(calls, error_codes=codes))
    hand = WujiHand(WUJI_JOINTS, serial=None, cutoff_hz=5.0)
    with pytest.raises(HardwareError, match="error codes"):
        hand.connect()
    assert ("write_joint_enabled", True) not in calls


@pytest.mark.parametrize(
    ("module", "backend", "extra"),
    [("flexivrdk", lambda: flexiv_arm(), "flexiv"), ("wujihandpy", lambda: WujiHand(WUJI_JOINTS, None, 5.0), "wuji")],
)
def test_missing_sdk_names_the_extra(monkeypatch, module, backend, extra):
    monkeypatch.setitem(sys.modules, module, None)  # makes `import module` raise ImportError
    with pytest.raises(HardwareError) as info:
        backend().connect()
    message = str(info.value)
    assert f"lerobot_teleoperator_anydexrt[{extra}]" in message and module in message
