"""Wire formats a glove client can speak: the plugin's own datagram (v1), GeoRT and Bidex.

The plugin's datagram is specified in `docs/glove-protocol.md`; this module is its reference
implementation (the simulated sender uses `encode`, the receiver `decode`). All decoders are pure
functions from bytes to a `Payload` and raise `DatagramError` for anything they cannot trust, so the
receiver can count the fault and drop the datagram.
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError

MAGIC = b"ADXG"
VERSION = 1
KIND_KEYPOINTS = 1  # 21 x 3 MediaPipe keypoints
KIND_FINGERTIPS = 2  # 5 x 3 fingertips, thumb..pinky
FLAG_WRIST_POSE = 0x01
FLAG_LEFT_HAND = 0x02
# magic, version, kind, flags, reserved, session, seq, source_time
_HEADER = struct.Struct("<4sBBBBIId")
_CRC = struct.Struct("<I")
_POINTS = {KIND_KEYPOINTS: 21, KIND_FINGERTIPS: 5}
MAX_DATAGRAM = _HEADER.size + 21 * 12 + 7 * 4 + _CRC.size

GEORT_SIZE = 21 * 3 * 4
# Bidex skeleton CSV: glove id, then 25 nodes x (x, y, z, qx, qy, qz, qw).
BIDEX_NODES = 25
# MANUS raw-skeleton node order as Bidex publishes it (root, thumb x4, then 5 nodes per finger
# starting at the metacarpal); MediaPipe skips the finger metacarpals.
BIDEX_TO_MEDIAPIPE = (0, 1, 2, 3, 4, 6, 7, 8, 9, 11, 12, 13, 14, 16, 17, 18, 19, 21, 22, 23, 24)


class DatagramError(AnyDexRTError):
    """A datagram is truncated, corrupted, of an unknown version or carries unusable values."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


@dataclass(frozen=True)
class Payload:
    """What a datagram carries; `session`/`seq` (and `left_hand`) are None for formats without them."""

    points: np.ndarray
    source_time: float | None = None
    session: int | None = None
    seq: int | None = None
    wrist_pose: np.ndarray | None = None
    left_hand: bool | None = None


def encode(
    points: np.ndarray,
    *,
    session: int,
    seq: int,
    source_time: float,
    wrist_pose: np.ndarray | None = None,
    left_hand: bool = False,
) -> bytes:
    """One v1 datagram for (21, 3) keypoints or (5, 3) fingertips in metres."""
    pts = np.asarray(points, dtype="<f4")
    kind = {(21, 3): KIND_KEYPOINTS, (5, 3): KIND_FINGERTIPS}.get(pts.shape)
    if kind is None:
        raise ValueError(f"points must be (21, 3) or (5, 3), got {pts.shape}")
    flags = (FLAG_WRIST_POSE if wrist_pose is not None else 0) | (FLAG_LEFT_HAND if left_hand else 0)
    body = _HEADER.pack(MAGIC, VERSION, kind, flags, 0, session & 0xFFFFFFFF, seq & 0xFFFFFFFF, source_time)
    body += pts.tobytes()
    if wrist_pose is not None:
        body += np.asarray(wrist_pose, dtype="<f4").reshape(7).tobytes()
    return body + _CRC.pack(zlib.crc32(body))


def decode(data: bytes) -> Payload:
    """Parse a v1 datagram; raise `DatagramError` (kinds `truncated`, `magic`, `version`, `crc`, `kind`)."""
    if len(data) < _HEADER.size + _CRC.size:
        raise DatagramError(
            "truncated", f"datagram of {len(data)} bytes is shorter than the {_HEADER.size}-byte header"
        )
    magic, version, kind, flags, _, session, seq, source_time = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise DatagramError("magic", "datagram does not start with the ADXG magic")
    if version != VERSION:
        raise DatagramError("version", f"datagram version {version} is not supported (this receiver speaks {VERSION})")
    n = _POINTS.get(kind)
    if n is None:
        raise DatagramError("kind", f"unknown payload kind {kind}")
    size = _HEADER.size + n * 12 + (28 if flags & FLAG_WRIST_POSE else 0) + _CRC.size
    if len(data) != size:
        raise DatagramError("truncated", f"datagram of {len(data)} bytes, expected {size}")
    (crc,) = _CRC.unpack_from(data, size - _CRC.size)
    if crc != zlib.crc32(data[: size - _CRC.size]):
        raise DatagramError("crc", "datagram checksum does not match")
    offset = _HEADER.size
    points = np.frombuffer(data, dtype="<f4", count=n * 3, offset=offset).reshape(n, 3).astype(np.float64)
    wrist = None
    if flags & FLAG_WRIST_POSE:
        wrist = np.frombuffer(data, dtype="<f4", count=7, offset=offset + n * 12).astype(np.float64)
    return Payload(points, source_time, session, seq, wrist, bool(flags & FLAG_LEFT_HAND))


def decode_geort(data: bytes) -> Payload:
    """GeoRT's message: raw float32 (21, 3) keypoints, no header, no timestamp."""
    if len(data) != GEORT_SIZE:
        raise DatagramError("truncated", f"GeoRT message of {len(data)} bytes, expected {GEORT_SIZE}")
    return Payload(np.frombuffer(data, dtype="<f4").reshape(21, 3).astype(np.float64))


def decode_bidex(data: bytes) -> Payload:
    """Bidex skeleton CSV (glove id + 25 x position, x-y-z-w quaternion) -> keypoints in the root node frame.

    The 40-value ergonomics variant carries joint angles only and cannot give fingertips.
    """
    try:
        values = np.array([float(v) for v in data.decode("ascii").strip().split(",")])
    except (UnicodeDecodeError, ValueError) as exc:
        raise DatagramError("garbage", "Bidex message is not a comma-separated list of numbers") from exc
    if values.size == 40:
        raise DatagramError(
            "kind", "Bidex ergonomics messages (40 angles) carry no positions; publish the skeleton form"
        )
    if values.size != 1 + BIDEX_NODES * 7:
        raise DatagramError(
            "truncated", f"Bidex skeleton message has {values.size} values, expected {1 + BIDEX_NODES * 7}"
        )
    nodes = values[1:].reshape(BIDEX_NODES, 7)
    pos, quat_xyzw = nodes[:, :3], nodes[0, 3:]
    norm = np.linalg.norm(quat_xyzw)
    if not np.isfinite(norm) or norm < 1e-6:
        raise DatagramError("nan", "Bidex root quaternion is zero or not finite")
    rot = Rotation.from_quat(quat_xyzw / norm).as_matrix()
    local = (pos - pos[0]) @ rot  # rows: R^T (p - root)
    return Payload(local[list(BIDEX_TO_MEDIAPIPE)])


DECODERS = {"anydexrt": decode, "geort": decode_geort, "bidex": decode_bidex}
