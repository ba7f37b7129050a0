"""`AnyDexRTManus.get_action()`: keys, retargeting in the loop, faults held back, the calibration-file pitfall.

The retargeter and hand are small stand-ins here (the real ones are tested in tests/retarget and by the
recording test), so these tests isolate the teleoperator's own logic.
"""

import json
import time

import numpy as np
import pytest
from lerobot.utils.errors import DeviceNotConnectedError

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features
from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig, TeleopConfigError
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove import GloveFrame, GloveSource
from lerobot_anydexrt.teleoperators.anydexrt_manus.safety import State


class StubHand:
    name = "stub"
    joint_names = [f"j{i}" for i in range(5)]
    lower, upper = np.full(5, -1.0), np.full(5, 1.0)

    def neutral_q(self):
        return np.zeros(5)


class StubRetargeter:
    """Joint i = 5 * (distance of fingertip i from the wrist - 0.1), clipped: moves when the hand moves."""

    def __init__(self):
        self.calls = 0
        self.fail = False
        self.operator_palms = []

    def set_operator(self, palm_length_m):
        self.operator_palms.append(palm_length_m)
        return 1.0

    def retarget(self, tips):
        self.calls += 1
        if self.fail:
            raise AnyDexRTError("boom")
        return np.clip(5 * (np.linalg.norm(tips, axis=1) - 0.1), -2, 2)

    def reset(self):
        pass


class ScriptedGlove(GloveSource):
    """Frames set by the test; host time = now unless told otherwise."""

    def __init__(self):
        super().__init__()
        self.frame = None

    def start(self):
        pass

    def stop(self):
        pass

    def latest(self):
        return self.frame

    def put(self, tips, seq, age=0.0):
        self.frame = GloveFrame(self.clock() - age, 0.0, seq, np.asarray(tips, dtype=float))


TIPS = np.tile([0.0, 0.0, 0.15], (5, 1))


@pytest.fixture
def teleop():
    cfg = AnyDexRTManusConfig(
        default_retargeter=True,
        id="glove_test",
        glove="sim",
        tracker="none",
        safety=SafetyConfig(engage_delay_s=0.0, smoothing_alpha=1.0),
    )
    t = AnyDexRTManus(cfg)
    t.hand = StubHand()
    t.retargeter = StubRetargeter()
    t.connect()
    t.glove = ScriptedGlove()
    yield t
    t.disconnect()


def _steps(t, n, **put):
    action = None
    for k in range(n):
        if put:
            t.glove.put(put["tips"], put.get("seq", 0) + k, put.get("age", 0.0))
        action = t.get_action()
        time.sleep(0.002)
    return action


def _hand(action):
    return np.array([action[k] for k in features.hand_action_keys(StubHand())])


def test_action_has_every_robot_key_and_the_raw_operator_data(teleop):
    action = _steps(teleop, 3, tips=TIPS)
    assert list(action) == features.action_keys(StubHand()) + features.operator_keys()
    assert list(teleop.action_features) == list(action)
    assert all(isinstance(v, float) and np.isfinite(v) for v in action.values())
    assert [action[f"glove.{f}.z"] for f in ("thumb", "pinky")] == [0.15, 0.15]
    assert teleop.state is State.ENGAGED and np.all(_hand(action) > 0)


def test_each_glove_frame_is_retargeted_once(teleop):
    teleop.glove.put(TIPS, 1)
    for _ in range(5):
        teleop.get_action()
    assert teleop.retargeter.calls == 1


@pytest.mark.parametrize(
    "bad, kind",
    [
        (np.full((5, 3), np.nan), "glove.nan"),
        (np.full((5, 3), np.inf), "glove.nan"),
        (np.zeros((4, 3)), "glove.shape"),
        (TIPS * 1000, "glove.range"),
    ],
)
def test_bad_frames_never_reach_the_action(teleop, bad, kind):
    good = _hand(_steps(teleop, 20, tips=TIPS))
    action = _steps(teleop, 5, tips=bad, seq=100)
    np.testing.assert_array_equal(_hand(action), good)
    assert teleop.faults.count(kind) == 5 and teleop.state is State.HOLDING
    assert action["glove.thumb.z"] == 0.15  # the echo keeps the last trusted input


def test_retargeter_errors_are_counted_and_held(teleop):
    good = _hand(_steps(teleop, 20, tips=TIPS))
    teleop.retargeter.fail = True
    action = _steps(teleop, 3, tips=TIPS * 0.9, seq=50)
    np.testing.assert_array_equal(_hand(action), good)
    assert teleop.faults.count("retarget.error") == 3


def test_stale_glove_holds_then_stops(teleop):
    good = _hand(_steps(teleop, 20, tips=TIPS))
    action = _steps(teleop, 2, tips=TIPS * 1.5, seq=200, age=0.2)
    np.testing.assert_array_equal(_hand(action), good)
    _steps(teleop, 1, tips=TIPS * 1.5, seq=300, age=1.0)
    assert teleop.state is State.STOPPED


def test_get_action_needs_connect():
    t = AnyDexRTManus(AnyDexRTManusConfig(default_retargeter=True, id="unconnected"))
    with pytest.raises(DeviceNotConnectedError):
        t.get_action()


def test_a_foreign_calibration_json_does_not_break_the_constructor(tmp_path):
    (tmp_path / "mine.json").write_text(json.dumps({"artifact": "x", "anchors": [1, 2, 3]}))
    t = AnyDexRTManus(AnyDexRTManusConfig(default_retargeter=True, id="mine", calibration_dir=tmp_path))
    assert t.calibration == {}
    t._save_calibration()
    assert json.loads((tmp_path / "mine.json").read_text())["anchors"] == [1, 2, 3]


@pytest.mark.parametrize(
    "kwargs",
    [
        {"glove": "vr"},
        {"tracker": "kinect"},
        {"glove": "replay"},
        {"home_tcp": [0.0] * 3},
        {"glove_preset": "dataglove"},
        {"safety": SafetyConfig(smoothing_alpha=0.0)},
        {"safety": SafetyConfig(hold_after_s=1.0, stop_after_s=0.5)},
        {"safety": SafetyConfig(workspace_min=[1, 0, 0], workspace_max=[0, 1, 1])},
    ],
)
def test_bad_settings_are_clear_errors(kwargs):
    with pytest.raises(TeleopConfigError, match="--teleop"):
        AnyDexRTManusConfig(**kwargs)


def test_connect_for_calibration_loads_no_retargeter(monkeypatch):
    """lerobot-calibrate connects with calibrate=False: no default may be trained before the session starts."""
    loads = []
    t = AnyDexRTManus(
        AnyDexRTManusConfig(
            default_retargeter=True,
            id="calib_connect",
            glove="sim",
            tracker="none",
            safety=SafetyConfig(engage_delay_s=0.0),
        )
    )
    t.hand = StubHand()
    monkeypatch.setattr(t, "load_retargeter", lambda: loads.append(1) or setattr(t, "retargeter", StubRetargeter()))
    t.connect(calibrate=False)
    try:
        assert loads == [] and not t.is_calibrated and t.is_connected
        t.glove = ScriptedGlove()
        t.glove.put(TIPS, 1)
        t.get_action()  # used without calibrating: the retargeter is loaded on first use
        assert loads == [1] and t.retargeter.calls == 1
    finally:
        t.disconnect()


def test_the_operator_palm_scales_the_hand_to_the_retargeters_training_hand(monkeypatch):
    from lerobot_anydexrt.teleoperators.anydexrt_manus import anydexrt_manus

    stub = StubRetargeter()
    monkeypatch.setattr(anydexrt_manus, "load_retargeter", lambda *args: stub)
    cfg = AnyDexRTManusConfig(
        default_retargeter=True, id="palm_test", glove="sim", tracker="none", operator_palm_m=0.082
    )
    t = AnyDexRTManus(cfg)
    t.hand = StubHand()
    t.load_retargeter()
    assert stub.operator_palms == [0.082]
    with pytest.raises(TeleopConfigError, match="operator_palm_m"):
        AnyDexRTManusConfig(
            default_retargeter=True, id="palm_test", glove="sim", tracker="none", operator_palm_m=82.0
        )  # millimetres


def _keypoints(palm_m):
    """21 MediaPipe keypoints of the simulated operator's open hand, scaled to a palm of `palm_m`."""
    from lerobot_anydexrt.human.hand_size import palm_length
    from lerobot_anydexrt.human.operator import SimulatedOperator

    op = SimulatedOperator.create(0)
    kp = op.skeleton.forward(op.skeleton.neutral_q())
    return kp * (palm_m / palm_length(kp))


@pytest.fixture
def measuring(monkeypatch):
    from lerobot_anydexrt.teleoperators.anydexrt_manus import anydexrt_manus

    def make(**kw):
        stub = StubRetargeter()
        monkeypatch.setattr(anydexrt_manus, "load_retargeter", lambda *args: stub)
        t = AnyDexRTManus(
            AnyDexRTManusConfig(default_retargeter=True, id="palm_test", glove="sim", tracker="none", **kw)
        )
        t.hand = StubHand()
        t.connect()
        t.glove = ScriptedGlove()
        return t, stub

    return make


def test_the_operator_palm_is_measured_once_on_the_first_trusted_frame(measuring):
    t, stub = measuring()
    try:
        t.glove.put(np.full((21, 3), np.nan), 0)  # untrusted frames measure nothing
        t.get_action()
        for seq, palm in enumerate((0.09, 0.07), start=1):
            t.glove.frame = GloveFrame(t.clock(), 0.0, seq, _keypoints(palm))
            action = t.get_action()
        assert stub.operator_palms == [None, pytest.approx(0.09)]  # None: as measured, until the glove is read
        assert action[features.PALM_KEY] == pytest.approx(0.09)  # recorded, so a re-retargeting run can match it
    finally:
        t.disconnect()


def test_no_size_match_and_an_implausible_palm_leave_the_hand_as_measured(measuring):
    t, stub = measuring(size_match=False)
    t.glove.frame = GloveFrame(t.clock(), 0.0, 1, _keypoints(0.09))
    assert t.get_action()[features.PALM_KEY] == 0.0 and stub.operator_palms == [None]
    t.disconnect()
    t, stub = measuring()
    t.glove.frame = GloveFrame(t.clock(), 0.0, 1, _keypoints(0.02))  # 20 mm: not a palm
    assert t.get_action()[features.PALM_KEY] == 0.0 and stub.operator_palms == [None]
    assert t.faults.count("glove.implausible") == 1
    t.disconnect()


class Explodes(Exception):
    pass


@pytest.mark.parametrize("error", [IndexError("index 100000 is out of bounds"), ZeroDivisionError(), Explodes()])
def test_no_retargeter_exception_escapes_get_action_and_teleop_follows_again(teleop, error):
    good = _hand(_steps(teleop, 20, tips=TIPS))

    def broken(tips):
        raise error

    working, teleop.retargeter.retarget = teleop.retargeter.retarget, broken
    action = _steps(teleop, 5, tips=TIPS * 0.9, seq=50)
    np.testing.assert_array_equal(_hand(action), good)
    assert teleop.faults.count(f"retarget.exception.{type(error).__name__}") == 5
    teleop.retargeter.retarget = working
    action = _steps(teleop, 20, tips=TIPS * 1.2, seq=100)
    assert teleop.state is State.ENGAGED and not np.array_equal(_hand(action), good)


def test_an_exception_anywhere_in_the_step_holds_the_last_command(teleop, monkeypatch):
    good = _hand(_steps(teleop, 20, tips=TIPS))
    monkeypatch.setattr(teleop.safety, "step", lambda *a: 1 / 0)
    action = _steps(teleop, 3, tips=TIPS, seq=50)
    np.testing.assert_array_equal(_hand(action), good)
    assert teleop.faults.count("teleop.error.ZeroDivisionError") == 3


def test_a_new_glove_stream_stops_and_re_engages_under_the_gate(teleop):
    _steps(teleop, 20, tips=TIPS)
    assert teleop.state is State.ENGAGED
    teleop.safety.cfg.engage_delay_s = 0.5  # so the re-engage is visible
    teleop.glove.frame = GloveFrame(teleop.clock(), 0.0, 500, TIPS, stream=2)
    teleop.get_action()
    assert teleop.state is State.STOPPED and teleop.faults.count("safety.stop") == 1


def test_plausible_garbage_never_drives_the_hand(teleop):
    good = _hand(_steps(teleop, 20, tips=TIPS))
    rng = np.random.default_rng(0)
    for k, garbage in enumerate([np.zeros((5, 3)), *rng.uniform(-0.44, 0.44, (30, 5, 3))]):
        teleop.glove.put(garbage, 100 + k)
        np.testing.assert_array_equal(_hand(teleop.get_action()), good)
    assert teleop.faults.count("glove.implausible") == 31


@pytest.mark.parametrize("threads", [1, 0])
def test_retargeting_runs_with_the_configured_threads_and_the_process_keeps_its_own(monkeypatch, threads):
    """`inference_threads` caps BLAS / OpenMP only inside the retargeting call (0: no cap)."""
    import pykdtree.kdtree  # noqa: F401 - the solver's OpenMP library, loaded as by a real retargeter
    from threadpoolctl import threadpool_info, threadpool_limits

    from lerobot_anydexrt.teleoperators.anydexrt_manus import anydexrt_manus

    seen = []

    class CountingRetargeter(StubRetargeter):
        def retarget(self, tips):
            seen.append({lib["filepath"]: lib["num_threads"] for lib in threadpool_info()})
            return super().retarget(tips)

    monkeypatch.setattr(anydexrt_manus, "load_retargeter", lambda *args: CountingRetargeter())
    cfg = AnyDexRTManusConfig(glove="sim", tracker="none", inference_threads=threads)
    t = AnyDexRTManus(cfg)
    t.hand = StubHand()
    with threadpool_limits(limits=2):  # the process's own setting, e.g. a policy's
        t.connect()
        t.glove = ScriptedGlove()
        t.glove.put(TIPS, 1)
        t.get_action()
        after = {lib["filepath"]: lib["num_threads"] for lib in threadpool_info()}
        t.disconnect()
    assert seen and set(seen[0]) == set(after)
    assert set(seen[0].values()) == ({1} if threads == 1 else set(after.values()))
    assert set(after.values()) == {2}
