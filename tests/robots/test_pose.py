import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import TOOL_DOWN_QUAT, Hemisphere, join, quat_mul


def _tool_down_turned(angle: float) -> np.ndarray:
    """The tool-down pose turned by `angle` about the base y axis, as `join` signs it (qw >= 0)."""
    turn = (np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0)
    return join(np.zeros(3), quat_mul(turn, TOOL_DOWN_QUAT))


def test_a_stream_around_tool_down_flips_with_qw_first_but_not_in_one_hemisphere():
    poses = [_tool_down_turned(a) for a in (0.02, -0.02, 0.05, -0.03, 0.01, -0.2, 0.3)]
    raw = np.array([p[3:] for p in poses])
    assert np.any(np.sum(raw[1:] * raw[:-1], axis=1) < 0)  # qw >= 0 flips the whole quaternion
    keeper = Hemisphere()
    kept = np.array([keeper.keep(p)[3:] for p in poses])
    assert np.all(np.sum(kept[1:] * kept[:-1], axis=1) > 0)
    assert kept[0] @ np.array(TOOL_DOWN_QUAT) > 0  # the first one on the reference's side
    np.testing.assert_allclose(np.abs(kept), np.abs(raw))  # the same orientations


def test_a_new_session_starts_from_the_reference_and_garbage_does_not_steer_it():
    keeper = Hemisphere()
    keeper.keep(_tool_down_turned(2.5))
    keeper.keep(np.full(7, np.nan))
    keeper.reset()
    assert keeper.keep(_tool_down_turned(0.01))[3:] @ np.array(TOOL_DOWN_QUAT) > 0
