import ctypes
import logging
import platform
import struct

import pytest

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.wakeups import PROCESS_WAKEUPS, PromptWakeups

linux_only = pytest.mark.skipif(platform.system() != "Linux", reason="prctl timer slack is Linux's")


def timer_slack() -> int:
    return ctypes.CDLL(None).prctl(30, 0, 0, 0, 0)


@linux_only
def test_first_holder_applies_last_restores(tmp_path):
    device = tmp_path / "qos"
    device.write_bytes(b"")
    wakeups, before = PromptWakeups(device), timer_slack()
    wakeups.acquire()
    wakeups.acquire()
    assert timer_slack() == 1
    assert struct.unpack("i", device.read_bytes()) == (0,)
    wakeups.release()
    assert wakeups.held and timer_slack() == 1
    wakeups.release()
    assert not wakeups.held and timer_slack() == before
    wakeups.release()  # one too many is harmless
    assert timer_slack() == before


@linux_only
def test_refused_latency_request_warns_once_and_keeps_going(tmp_path, caplog):
    wakeups = PromptWakeups(tmp_path / "missing")
    with caplog.at_level(logging.WARNING):
        for _ in range(2):
            wakeups.acquire()
            assert timer_slack() == 1
            wakeups.release()
    warnings = [r for r in caplog.records if "wake-up latency" in r.getMessage()]
    assert len(warnings) == 1 and "--robot.prompt_wakeups=false" in warnings[0].getMessage()


def test_robot_holds_wakeups_while_connected_only():
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="wakeups"))
    quiet = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="quiet", prompt_wakeups=False))
    quiet.connect()
    assert not PROCESS_WAKEUPS.held
    robot.connect()
    assert PROCESS_WAKEUPS.held
    robot.disconnect()
    robot.disconnect()
    quiet.disconnect()
    assert not PROCESS_WAKEUPS.held
