"""The glove wire formats: v1 round trip, every corruption rejected with its kind, GeoRT and Bidex decoders."""

import struct

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove import protocol as p


def _keypoints(seed=0):
    return np.random.default_rng(seed).uniform(-0.1, 0.2, (21, 3))


def test_v1_round_trip_keypoints_with_wrist_pose():
    kp, wrist = _keypoints(), np.array([0.1, 0.2, 0.3, 1.0, 0.0, 0.0, 0.0])
    data = p.encode(kp, session=7, seq=42, source_time=12.5, wrist_pose=wrist, left_hand=True)
    out = p.decode(data)
    assert (out.session, out.seq, out.source_time, out.left_hand) == (7, 42, 12.5, True)
    np.testing.assert_allclose(out.points, kp, atol=1e-7)
    np.testing.assert_allclose(out.wrist_pose, wrist, atol=1e-7)
    assert len(data) == p.MAX_DATAGRAM - p.TAG_SIZE


def test_v1_round_trip_fingertips_without_pose():
    tips = _keypoints()[:5]
    out = p.decode(p.encode(tips, session=1, seq=2**32 + 3, source_time=0.0))
    assert out.points.shape == (5, 3) and out.wrist_pose is None and out.seq == 3


@pytest.mark.parametrize(
    "mutate, kind",
    [
        (lambda d: d[:10], "truncated"),
        (lambda d: d[:-1], "truncated"),
        (lambda d: b"XXXX" + d[4:], "magic"),
        (lambda d: d[:4] + bytes([9]) + d[5:], "version"),
        (lambda d: d[:5] + bytes([7]) + d[6:], "kind"),
        (lambda d: d[:30] + bytes([d[30] ^ 0xFF]) + d[31:], "crc"),
    ],
)
def test_v1_corruption_is_rejected_with_its_kind(mutate, kind):
    data = p.encode(_keypoints(), session=1, seq=1, source_time=1.0)
    with pytest.raises(p.DatagramError) as err:
        p.decode(mutate(data))
    assert err.value.kind == kind and isinstance(err.value, AnyDexRTError)


def test_random_garbage_never_decodes():
    rng = np.random.default_rng(0)
    for n in (0, 3, 24, 280, 308, 1000):
        with pytest.raises(p.DatagramError):
            p.decode(rng.bytes(n))


def test_encode_refuses_wrong_shape():
    with pytest.raises(ValueError):
        p.encode(np.zeros((4, 3)), session=0, seq=0, source_time=0.0)


def test_geort_decoder():
    kp = _keypoints().astype(np.float32)
    np.testing.assert_array_equal(p.decode_geort(kp.tobytes()).points, kp)
    with pytest.raises(p.DatagramError, match="252"):
        p.decode_geort(kp.tobytes()[:100])


def _bidex_message(local, root_pos, root_rot):
    pos = root_pos + root_rot.apply(local)
    quat = np.tile(root_rot.as_quat(), (25, 1))
    values = np.concatenate([[3.0], np.concatenate([pos, quat], axis=1).reshape(-1)])
    return ",".join(f"{v:.9f}" for v in values).encode()


def test_bidex_skeleton_is_expressed_in_the_root_frame_and_mapped_to_mediapipe():
    local = np.random.default_rng(1).uniform(-0.1, 0.1, (25, 3))
    local[0] = 0.0
    rot = Rotation.from_euler("xyz", [30, -20, 70], degrees=True)
    out = p.decode_bidex(_bidex_message(local, np.array([1.0, 2.0, 0.5]), rot))
    np.testing.assert_allclose(out.points, local[list(p.BIDEX_TO_MEDIAPIPE)], atol=1e-6)
    assert out.points.shape == (21, 3)


@pytest.mark.parametrize(
    "message, kind",
    [(b"1,2,3", "truncated"), (b"a,b,c", "garbage"), (b"\xff\xfe", "garbage"), (",".join(["1"] * 40).encode(), "kind")],
)
def test_bidex_bad_messages(message, kind):
    with pytest.raises(p.DatagramError) as err:
        p.decode_bidex(message)
    assert err.value.kind == kind


def test_header_layout_is_the_documented_one():
    data = p.encode(np.zeros((5, 3)), session=0x01020304, seq=5, source_time=2.0)
    magic, version, kind, flags, _, session, seq, t = struct.unpack_from("<4sBBBBIId", data)
    assert (magic, version, kind, flags, session, seq, t) == (b"ADXG", 1, 2, 0, 0x01020304, 5, 2.0)


KEY = b"0123456789abcdef-shared-glove-key"


def test_v2_signed_round_trip_and_every_forgery_is_refused():
    data = p.encode(_keypoints(), session=3, seq=9, source_time=1.0, key=KEY)
    assert data[4] == p.VERSION_SIGNED and len(data) == 280 + p.TAG_SIZE
    np.testing.assert_allclose(p.decode(data, key=KEY).points, _keypoints(), atol=1e-7)
    assert p.decode(data).seq == 9  # a receiver without the key reads v2 without checking the tag
    forged = []
    unsigned = p.encode(_keypoints(), session=3, seq=9, source_time=1.0)
    forged.append(unsigned)  # v1 while a key is set
    forged.append(p.encode(_keypoints(), session=3, seq=9, source_time=1.0, key=b"another-key-of-16+bytes"))
    body = bytearray(data[: -p.TAG_SIZE - 4])
    body[30] ^= 0xFF  # a changed point with a recomputed CRC keeps the old tag
    body = bytes(body)
    forged.append(body + struct.pack("<I", __import__("zlib").crc32(body)) + data[-p.TAG_SIZE :])
    for bad in forged:
        with pytest.raises(p.DatagramError) as err:
            p.decode(bad, key=KEY)
        assert err.value.kind == "auth"


def test_the_key_comes_from_a_file_or_the_environment(tmp_path, monkeypatch):
    monkeypatch.delenv(p.KEY_ENV, raising=False)
    assert p.load_key(None) is None
    (tmp_path / "k").write_bytes(KEY + b"\n")
    assert p.load_key(tmp_path / "k") == KEY
    monkeypatch.setenv(p.KEY_ENV, KEY.decode())
    assert p.load_key(None) == KEY
    (tmp_path / "short").write_bytes(b"abc")
    with pytest.raises(AnyDexRTError, match="at least 16"):
        p.load_key(tmp_path / "short")
    with pytest.raises(AnyDexRTError, match="live_key_file"):
        p.load_key(tmp_path / "missing")
