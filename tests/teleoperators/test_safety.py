"""Safety pipeline: watchdog, engage gate, clutch, smoothing, clamps, velocity limit, non-finite guard."""

import dataclasses
import logging

import numpy as np
import pytest

from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.teleoperators.anydexrt_manus import poses
from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus.safety import Clutch, SafetyPipeline, State

D = 4
LOWER, UPPER = np.full(D, -1.0), np.full(D, 1.0)
HOME_TCP = np.array([0.55, 0.0, 0.35, 0.0, 0.0, 1.0, 0.0])
WRIST = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0])
DT = 0.01


def make(**overrides):
    cfg = dataclasses.replace(SafetyConfig(), **overrides)
    return SafetyPipeline(cfg, LOWER, UPPER, np.zeros(D), HOME_TCP, FaultLog(logging.getLogger("test"), "test"))


def run(pipe, n, q, wrist=WRIST, t0=0.0, glove_age=0.0, tracker_age=0.0):
    cmd = None
    for i in range(n):
        cmd = pipe.step(t0 + i * DT, q, wrist, glove_age, tracker_age)
    return cmd, t0 + n * DT


def test_engages_only_after_fresh_inputs_for_the_delay():
    pipe = make(engage_delay_s=0.2)
    cmd, t = run(pipe, 15, np.full(D, 0.3))
    assert pipe.state is State.WAITING and np.all(cmd.hand_q == 0)
    cmd, t = run(pipe, 10, np.full(D, 0.3), t0=t)
    assert pipe.state is State.ENGAGED and np.all(cmd.hand_q > 0)


def test_manual_engage_when_auto_is_off():
    pipe = make(auto_engage=False, engage_delay_s=0.0)
    run(pipe, 5, np.zeros(D))
    assert pipe.state is State.WAITING
    pipe.engage()
    run(pipe, 2, np.zeros(D), t0=1.0)
    assert pipe.state is State.ENGAGED
    pipe.disengage()
    run(pipe, 2, np.zeros(D), t0=2.0)
    assert pipe.state is State.WAITING


def test_first_engage_moves_from_home_under_the_velocity_limit():
    # No operator's hand retargets exactly to the home pose, so the first engage is not pose-gated.
    pipe = make(engage_delay_s=0.05, engage_max_joint_error_rad=0.5, smoothing_alpha=1.0, max_joint_vel=2.0)
    prev = pipe.command.hand_q
    for i in range(20):
        cmd = pipe.step(i * DT, np.array([0.9, 0, 0, 0]), WRIST, 0, 0)
        assert np.max(np.abs(cmd.hand_q - prev)) <= 2.0 * DT + 1e-9
        prev = cmd.hand_q
    assert pipe.state is State.ENGAGED and pipe.faults.count("safety.engage_refused") == 0
    assert 0.2 < cmd.hand_q[0] < 0.9  # on its way, at 2 rad/s


def test_gate_refuses_to_re_engage_far_from_where_the_hand_was_left():
    pipe = make(engage_delay_s=0.0, engage_max_joint_error_rad=0.5, smoothing_alpha=1.0)
    run(pipe, 20, np.zeros(D))
    pipe.disengage()
    run(pipe, 20, np.array([0.9, 0, 0, 0]), t0=1.0)
    assert pipe.state is State.WAITING and pipe.faults.count("safety.engage_refused") == 20
    assert np.all(pipe.command.hand_q == 0)
    run(pipe, 2, np.array([0.4, 0, 0, 0]), t0=2.0)
    assert pipe.state is State.ENGAGED


def test_stale_input_holds_then_stops_and_requires_re_engage():
    pipe = make(engage_delay_s=0.1, hold_after_s=0.1, stop_after_s=0.5, smoothing_alpha=1.0)
    cmd, t = run(pipe, 40, np.full(D, 0.2))
    held = cmd.hand_q.copy()
    cmd, t = run(pipe, 5, np.full(D, 0.9), t0=t, glove_age=0.2)  # stale glove: hold
    assert pipe.state is State.HOLDING and np.array_equal(cmd.hand_q, held)
    cmd, t = run(pipe, 5, None, t0=t)  # no trusted frame: hold
    assert np.array_equal(cmd.hand_q, held)
    cmd, t = run(pipe, 1, np.full(D, 0.9), t0=t, tracker_age=0.6)  # vanished tracker: stop
    assert pipe.state is State.STOPPED and np.array_equal(cmd.hand_q, held)
    cmd, t = run(pipe, 5, np.full(D, 0.3), t0=t)  # fresh again, but within the engage delay
    assert pipe.state is State.STOPPED and np.array_equal(cmd.hand_q, held)
    run(pipe, 10, np.full(D, 0.3), t0=t)
    assert pipe.state is State.ENGAGED
    assert pipe.faults.count("safety.hold") == 1 and pipe.faults.count("safety.stop") == 1


def test_joint_limits_and_workspace_are_clamped():
    pipe = make(
        engage_delay_s=0.0, smoothing_alpha=1.0, max_joint_vel=1e3, max_linear_vel=1e3, engage_max_joint_error_rad=10
    )
    far = WRIST.copy()
    far[:3] += [5.0, -5.0, 5.0]
    run(pipe, 1, np.zeros(D))
    cmd, _ = run(pipe, 3, np.array([5.0, -5.0, 0.5, 0.0]), wrist=far, t0=1.0)
    np.testing.assert_allclose(cmd.hand_q, [1.0, -1.0, 0.5, 0.0])
    np.testing.assert_allclose(cmd.tcp[:3], [0.80, -0.45, 0.75])


def test_velocity_limit_caps_every_step():
    pipe = make(engage_delay_s=0.0, smoothing_alpha=1.0, max_joint_vel=2.0, max_linear_vel=0.1, max_angular_vel=0.5)
    turn = poses.split(poses.from_xyz_rpy([0, 0, 0], [0, 0, 90]))[1]
    moved = poses.join(WRIST[:3] + [0.1, 0.0, 0.0], turn * poses.split(WRIST)[1])
    run(pipe, 1, np.zeros(D))
    prev = pipe.command
    for i in range(1, 21):
        cmd = pipe.step(i * DT, np.full(D, 0.7), moved, 0, 0)
        assert np.max(np.abs(cmd.hand_q - prev.hand_q)) <= 2.0 * DT + 1e-9
        assert np.linalg.norm(cmd.tcp[:3] - prev.tcp[:3]) <= 0.1 * DT + 1e-9
        angle = (poses.split(prev.tcp)[1].inv() * poses.split(cmd.tcp)[1]).magnitude()
        assert angle <= 0.5 * DT + 1e-9
        prev = cmd
    assert cmd.hand_q[0] == pytest.approx(0.4)  # 2 rad/s for 0.2 s


def test_a_stalled_loop_does_not_allow_a_jump():
    pipe = make(engage_delay_s=0.0, smoothing_alpha=1.0, max_joint_vel=2.0, max_step_s=0.05)
    run(pipe, 1, np.zeros(D))
    cmd = pipe.step(10.0, np.full(D, 0.7), WRIST, 0, 0)
    assert np.max(cmd.hand_q) == pytest.approx(0.1)


def test_smoothing_lags_a_step_input():
    pipe = make(engage_delay_s=0.0, smoothing_alpha=0.5, max_joint_vel=1e3)
    run(pipe, 1, np.zeros(D))
    cmd = pipe.step(1.0, np.full(D, 0.4), WRIST, 0, 0)
    np.testing.assert_allclose(cmd.hand_q, 0.2)
    cmd = pipe.step(1.01, np.full(D, 0.4), WRIST, 0, 0)
    np.testing.assert_allclose(cmd.hand_q, 0.3)


def test_non_finite_target_never_becomes_a_command():
    pipe = make(engage_delay_s=0.0)
    cmd, t = run(pipe, 5, np.full(D, 0.1))
    bad = pipe.step(t, np.full(D, np.nan), WRIST, 0, 0)
    assert np.array_equal(bad.hand_q, cmd.hand_q) and pipe.faults.count("safety.input.hand") == 1


def test_clutch_moves_relative_to_the_pose_at_engage():
    clutch = Clutch(scale=0.5)
    wrist0 = poses.from_xyz_rpy([1.0, 2.0, 3.0], [0, 0, 30])
    clutch.anchor(wrist0, HOME_TCP)
    np.testing.assert_allclose(clutch.target(wrist0), HOME_TCP, atol=1e-12)
    moved = poses.join(
        poses.split(wrist0)[0] + [0.2, 0, 0],
        poses.split(poses.from_xyz_rpy([0, 0, 0], [0, 0, 90]))[1] * poses.split(wrist0)[1],
    )
    target = clutch.target(moved)
    np.testing.assert_allclose(target[:3], HOME_TCP[:3] + [0.1, 0, 0], atol=1e-12)
    rel = poses.split(target)[1] * poses.split(HOME_TCP)[1].inv()
    np.testing.assert_allclose(rel.as_euler("xyz", degrees=True), [0, 0, 90], atol=1e-9)


BAD_WRISTS = [
    np.array([np.nan, 0, 1, 1, 0, 0, 0]),
    np.array([0.0, 0, 1, 0, 0, 0, 0]),  # zero quaternion
    np.array([0.0, 0, 1, np.inf, 0, 0, 0]),
    np.zeros(3),
]
BAD_TARGETS = [np.full(D, np.nan), np.array([0.1, np.inf, 0, 0]), np.zeros(D + 1)]


@pytest.mark.parametrize("bad", [("wrist", w) for w in BAD_WRISTS] + [("hand", q) for q in BAD_TARGETS])
def test_a_transient_bad_input_holds_then_follows_again(bad):
    """One NaN pose, a zero quaternion or a NaN target: hold, count, then follow again (no freeze)."""
    what, value = bad
    pipe = make(engage_delay_s=0.0)
    cmd, t = run(pipe, 10, np.full(D, 0.1))
    for _ in range(3):
        q, wrist = (np.full(D, 0.1), value) if what == "wrist" else (value, WRIST)
        held = pipe.step(t, q, wrist, 0, 0)
        t += DT
        assert np.array_equal(held.hand_q, cmd.hand_q) and np.all(np.isfinite(held.tcp))
    assert pipe.state is State.HOLDING and pipe.faults.count(f"safety.input.{what}") == 3
    cmd, t = run(pipe, 20, np.full(D, 0.5), t0=t)
    assert pipe.state is State.ENGAGED and np.all(cmd.hand_q > 0.3) and np.all(np.isfinite(cmd.tcp))


def test_garbage_for_longer_than_the_stop_time_stops_and_re_engages_under_the_gate():
    pipe = make(engage_delay_s=0.05, stop_after_s=0.2, engage_max_joint_error_rad=0.3)
    cmd, t = run(pipe, 30, np.full(D, 0.1))
    cmd, t = run(pipe, 30, np.full(D, np.nan), t0=t)  # fresh but unusable for 0.3 s
    assert pipe.state is State.STOPPED
    _, t = run(pipe, 20, np.full(D, 0.9), t0=t)  # sane again but far from where the hand was left
    assert pipe.state is State.STOPPED and pipe.faults.count("safety.engage_refused") > 0
    cmd2, t = run(pipe, 20, np.full(D, 0.15), t0=t)
    assert pipe.state is State.ENGAGED


def test_restart_requires_re_engaging():
    pipe = make(engage_delay_s=0.1)
    _, t = run(pipe, 20, np.full(D, 0.1))
    pipe.restart("another sender")
    assert pipe.state is State.STOPPED
    pipe.step(t, np.full(D, 0.1), WRIST, 0, 0)
    assert pipe.state is State.STOPPED  # the engage delay runs again
    run(pipe, 15, np.full(D, 0.1), t0=t + DT)
    assert pipe.state is State.ENGAGED
