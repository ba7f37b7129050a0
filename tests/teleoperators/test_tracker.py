"""Trackers: sim determinism, none, the openvr extra message, the mounting transform."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.teleoperators.anydexrt_manus import poses
from lerobot_anydexrt.teleoperators.anydexrt_manus.tracker import Mounting, NoTracker, OpenVRTracker, SimTracker


class FakeClock:
    def __init__(self, t=100.0):
        self.t = t

    def __call__(self):
        return self.t


def test_sim_tracker_is_deterministic_smooth_and_ticks_at_its_rate():
    clock = FakeClock()
    a, b = SimTracker(rate=90, seed=3, clock=clock), SimTracker(rate=90, seed=3, clock=clock)
    assert a.latest() is None and a.age() == float("inf")
    a.start(), b.start()
    clock.t += 1.005
    sa, sb = a.latest(), b.latest()
    np.testing.assert_array_equal(sa.pose, sb.pose)
    assert sa.host_time == pytest.approx(100.0 + 90 / 90) and a.age() == pytest.approx(0.005)
    step = np.linalg.norm(a.pose_at(1.0)[:3] - a.pose_at(1.0 + 1 / 90)[:3])
    assert 0 < step < 0.005
    assert np.linalg.norm(a.pose_at(0.0)[3:]) == pytest.approx(1.0)


def test_no_tracker_is_always_fresh_identity():
    tracker = NoTracker(clock=FakeClock())
    np.testing.assert_array_equal(tracker.latest().pose, poses.IDENTITY_POSE)
    assert tracker.age() == 0.0


def test_openvr_missing_names_the_extra():
    try:
        import openvr  # noqa: F401
    except ImportError:
        with pytest.raises(HardwareError, match=r"\[vive\]"):
            OpenVRTracker("LHR-1234").start()
    else:
        pytest.skip("openvr is installed; the SteamVR message is checked on a machine without SteamVR")


def test_mounting_applies_strap_offset_then_world_axes():
    # Strap: the wrist is 5 cm along the tracker's x; world is SteamVR +y up, base is +z up.
    mount = Mounting(poses.from_xyz_rpy([0.05, 0, 0], [0, 0, 0]), Rotation.from_euler("x", 90, degrees=True))
    tracker_pose = poses.from_xyz_rpy([0.0, 1.0, 0.0], [0, 90, 0])  # 1 m up, turned about world y
    wrist = mount.wrist_in_base(tracker_pose)
    # The strap offset (tracker x) points to world -z; the world -> base rotation maps y -> z and -z -> y.
    np.testing.assert_allclose(wrist[:3], [0.0, 0.05, 1.0], atol=1e-12)
    assert wrist[3] >= 0
