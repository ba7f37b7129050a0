"""Loader, writer and validation of human data files; rotation of whole data sets."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.frames import MEDIAPIPE_TIPS, frames_from_keypoints
from lerobot_anydexrt.human.data import HumanData, concat, load_human, rotate_y, save_human
from lerobot_anydexrt.human.skeleton import HandSkeleton
from tests.conftest import SHARED

MEDIAPIPE_FILE = SHARED / "human" / "mediapipe_video_right.npz"


@pytest.fixture
def keypoints():
    sk = HandSkeleton.from_anthropometry()
    q = np.random.default_rng(0).uniform(sk.lower, sk.upper, (12, 5, 4))
    return sk.forward(q)


def test_project_npz_round_trip(tmp_path, keypoints):
    data = HumanData.from_keypoints(
        keypoints,
        labels=np.zeros((12, 4), bool),
        timestamps=np.arange(12) / 120.0,
        meta={"operator": 3},
    )
    loaded = load_human(save_human(tmp_path / "h.npz", data))
    for key, value in data.arrays().items():
        np.testing.assert_allclose(loaded.arrays()[key], value, atol=1e-6, err_msg=key)
    assert loaded.meta == {"operator": 3, "source": str(tmp_path / "h.npz")}


def test_plain_npy_keypoints_get_tips_and_frames(tmp_path, keypoints):
    np.save(tmp_path / "georT.npy", keypoints)
    data = load_human(tmp_path / "georT.npy")
    np.testing.assert_allclose(data.fingertips, keypoints[:, MEDIAPIPE_TIPS], atol=1e-6)
    np.testing.assert_allclose(data.frames, frames_from_keypoints(keypoints), atol=1e-5)
    assert data.labels is None and data.timestamps is None


def test_real_mediapipe_recording_loads_and_round_trips(tmp_path):
    data = load_human(MEDIAPIPE_FILE)
    assert len(data) == 621 and data.keypoints.shape == (621, 21, 3)
    frames = data.frames.astype(np.float64)
    np.testing.assert_allclose(
        np.swapaxes(frames, -1, -2) @ frames, np.broadcast_to(np.eye(3), frames.shape), atol=1e-5
    )
    again = load_human(save_human(tmp_path / "mp.npz", data))
    np.testing.assert_allclose(again.frames, data.frames, atol=1e-6)
    np.testing.assert_allclose(again.fingertips, data.fingertips, atol=1e-7)


def _write(tmp_path, name, **arrays):
    path = tmp_path / name
    if name.endswith(".npy"):
        np.save(path, arrays["array"])
    else:
        np.savez(path, **arrays)
    return path


def _kp():
    return HandSkeleton.from_anthropometry().forward(np.zeros((4, 5, 4)))


MALFORMED = {
    "wrong keypoint shape": (lambda: {"array": np.zeros((4, 20, 3))}, "h.npy", "shape (4, 20, 3)"),
    "NaN": (lambda: {"keypoints": np.where(np.arange(21)[:, None] == 8, np.nan, _kp())}, "h.npz", "NaN"),
    "millimetres": (lambda: {"array": _kp() * 1000}, "h.npy", "millimetres"),
    "centimetres": (lambda: {"keypoints": _kp() * 100}, "h.npz", "centimetres"),
    "empty": (lambda: {"array": np.zeros((0, 21, 3))}, "h.npy", "no samples"),
    "unknown key": (lambda: {"keypoints": _kp(), "joints": np.zeros((4, 20))}, "h.npz", "unknown arrays ['joints']"),
    "not wrist frame": (lambda: {"keypoints": _kp() + [0.3, 0.0, 0.5]}, "h.npz", "not in the wrist frame"),
    "tips without frames": (lambda: {"fingertips": _kp()[:, MEDIAPIPE_TIPS]}, "h.npz", "no `frames`"),
    "bad frames": (
        lambda: {"fingertips": _kp()[:, MEDIAPIPE_TIPS], "frames": np.ones((4, 5, 3, 3))},
        "h.npz",
        "not rotation matrices",
    ),
    "row mismatch": (lambda: {"keypoints": _kp(), "labels": np.zeros((3, 4))}, "h.npz", "3 rows"),
    "labels not binary": (lambda: {"keypoints": _kp(), "labels": np.full((4, 4), 2)}, "h.npz", "0 or 1"),
    "time backwards": (
        lambda: {"keypoints": _kp(), "timestamps": np.array([0.0, 0.2, 0.1, 0.3])},
        "h.npz",
        "backwards",
    ),
    "strings": (lambda: {"keypoints": np.full((4, 21, 3), "a")}, "h.npz", "dtype"),
    "meta not json": (lambda: {"keypoints": _kp(), "meta": np.array("{oops")}, "h.npz", "JSON"),
}


@pytest.mark.parametrize("case", MALFORMED)
def test_malformed_files_get_one_sentence_naming_the_file(tmp_path, case):
    build, name, fragment = MALFORMED[case]
    path = _write(tmp_path, name, **build())
    with pytest.raises(HumanDataError) as info:
        load_human(path)
    message = str(info.value)
    assert fragment in message and str(path) in message
    assert "\n" not in message and message.endswith(".")


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(HumanDataError, match="does not exist"):
        load_human(tmp_path / "nope.npz")
    (tmp_path / "text.npz").write_text("not numpy")
    with pytest.raises(HumanDataError, match="not a readable"):
        load_human(tmp_path / "text.npz")
    data = HumanData.from_keypoints(_kp())
    with pytest.raises(HumanDataError, match=r"\.npz"):
        save_human(tmp_path / "h.csv", data)


def test_rotation_moves_positions_and_frames_together(keypoints):
    data = HumanData.from_keypoints(keypoints)
    turned = rotate_y(data, 90.0)
    # The frames of the rotated keypoints are the rotated frames: the rule commutes with rotation.
    np.testing.assert_allclose(frames_from_keypoints(turned.keypoints), turned.frames, atol=1e-5)
    np.testing.assert_allclose(turned.fingertips[..., 0], data.fingertips[..., 2], atol=1e-6)  # z -> +x
    back = rotate_y(turned, -90.0)
    np.testing.assert_allclose(back.keypoints, data.keypoints, atol=1e-6)
    np.testing.assert_allclose(back.frames, data.frames, atol=1e-6)


def test_select_and_concat(keypoints):
    data = HumanData.from_keypoints(keypoints, labels=np.zeros((12, 4), bool))
    parts = [data.select(slice(0, 5)), data.select(slice(5, None))]
    joined = concat(parts)
    np.testing.assert_array_equal(joined.keypoints, data.keypoints)
    assert len(data.select(np.arange(12) % 3 == 0)) == 4
