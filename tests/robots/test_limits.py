import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import limits, pose

DOWN = np.array([0.5, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0])
LO, HI = np.array([0.25, -0.5, 0.05]), np.array([0.8, 0.5, 0.8])


def rotated(p, rotvec):
    return pose.with_rotation(p[:3], Rotation.from_rotvec(rotvec) * pose.to_rotation(p))


def angle_between(a, b):
    return float(np.linalg.norm(pose.rotation_delta(a, b)))


def test_step_toward_caps_distance_and_angle_separately():
    target = rotated(DOWN, [0.0, 0.0, 1.0])
    target[:3] += [0.1, 0.0, 0.0]
    step = pose.step_toward(DOWN, target, max_distance=0.01, max_angle=0.05)
    assert np.linalg.norm(step[:3] - DOWN[:3]) == pytest.approx(0.01)
    assert angle_between(DOWN, step) == pytest.approx(0.05)
    assert np.allclose(pose.step_toward(DOWN, target, 1.0, 2.0), target)


def test_limit_tcp_clamps_to_workspace_then_to_velocity():
    far = DOWN.copy()
    far[:3] = [2.0, 0.0, -1.0]  # outside the box on two axes
    sent = limits.limit_tcp(far, DOWN, LO, HI, max_distance=10.0, max_angle=1.0)
    assert np.allclose(sent[:3], [0.8, 0.0, 0.05])
    slow = limits.limit_tcp(far, DOWN, LO, HI, max_distance=0.02, max_angle=1.0)
    assert np.linalg.norm(slow[:3] - DOWN[:3]) == pytest.approx(0.02)


def test_limit_tcp_normalises_and_holds_orientation_of_a_zero_quaternion():
    scaled = DOWN.copy()
    scaled[3:] *= 3.0
    assert np.allclose(limits.limit_tcp(scaled, DOWN, LO, HI, 1.0, 1.0), DOWN)
    zero = DOWN.copy()
    zero[3:] = 0.0
    zero[0] = 0.55
    sent = limits.limit_tcp(zero, DOWN, LO, HI, 1.0, 1.0)
    assert np.allclose(sent[3:], DOWN[3:]) and sent[0] == pytest.approx(0.55)


def test_hold_nonfinite_replaces_only_bad_values():
    values, bad = limits.hold_nonfinite(np.array([1.0, np.nan, np.inf, -np.inf]), np.array([9.0, 8.0, 7.0, 6.0]))
    assert bad and values.tolist() == [1.0, 8.0, 7.0, 6.0]
    assert limits.hold_nonfinite(np.ones(2), np.zeros(2))[1] is False


def test_relative_caps_and_cap_relative():
    keys = ["hand.a.pos", "hand.b.pos"]
    assert limits.relative_caps(None, keys) is None
    assert limits.relative_caps(0.1, keys).tolist() == [0.1, 0.1]
    caps = limits.relative_caps({"hand.b.pos": 0.2}, keys)
    assert caps.tolist() == [np.inf, 0.2]
    q = limits.cap_relative(np.array([5.0, 5.0]), np.zeros(2), caps)
    assert q.tolist() == [5.0, 0.2]
    with pytest.raises(AnyDexRTError, match="unknown keys"):
        limits.relative_caps({"hand.c.pos": 0.1}, keys)
    with pytest.raises(AnyDexRTError, match="positive"):
        limits.relative_caps(0.0, keys)


def test_clamp_joints():
    assert limits.clamp_joints(np.array([-1.0, 0.5, 9.0]), np.zeros(3), np.ones(3)).tolist() == [0.0, 0.5, 1.0]


def test_limit_joint_step():
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.limits import limit_joint_step

    out = limit_joint_step(np.array([2.0, -2.0, 0.01]), np.zeros(3), 0.1)
    np.testing.assert_allclose(out, [0.1, -0.1, 0.01])
