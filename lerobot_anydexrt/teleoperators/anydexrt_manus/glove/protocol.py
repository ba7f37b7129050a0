"""Wire formats a glove client can speak: the plugin's own datagram (v1, v2 signed), GeoRT and Bidex.

The plugin's datagram is specified in `docs/glove-protocol.md`; this module is its reference
implementation (the simulated sender uses `encode`, the receiver `decode`). All decoders are pure
functions from bytes to a `Payload` and raise `DatagramError` for anything they cannot trust, so the
receiver can count the fault and drop the datagram. Version 2 is version 1 followed by an HMAC-SHA256
tag of a shared key, so a receiver given the key obeys only senders that hold it.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import struct
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError

MAGIC = b"ADXG"
VERSION = 1
VERSION_SIGNED = 2  # v1 layout + HMAC-SHA256 tag
TAG_SIZE = hashlib.sha256().digest_size
KEY_ENV = "ANYDEXRT_GLOVE_KEY"
MIN_KEY_BYTES = 16
KIND_KEYPOINTS = 1  # 21 x 3 MediaPipe keypoints
KIND_FINGERTIPS = 2  # 5 x 3 fingertips, thumb..pinky
FLAG_WRIST_POSE = 0x01
FLAG_LEFT_HAND = 0x02
# magic, version, kind, flags, reserved, session, seq, source_time
_HEADER = struct.Struct("<4sBBBBIId")
_CRC = struct.Struct("<I")
_POINTS = {KIND_KEYPOINTS: 21, KIND_FINGERTIPS: 5}
MAX_DATAGRAM = _HEADER.size + 21 * 12 + 7 * 4 + _CRC.size + TAG_SIZE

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
    key: bytes | None = None,
) -> bytes:
    """One datagram for (21, 3) keypoints or (5, 3) fingertips in metres: v1, or v2 signed with `key`."""
    pts = np.asarray(points, dtype="<f4")
    kind = {(21, 3): KIND_KEYPOINTS, (5, 3): KIND_FINGERTIPS}.get(pts.shape)
    if kind is None:
        raise ValueError(f"points must be (21, 3) or (5, 3), got {pts.shape}")
    flags = (FLAG_WRIST_POSE if wrist_pose is not None else 0) | (FLAG_LEFT_HAND if left_hand else 0)
    version = VERSION if key is None else VERSION_SIGNED
    header = (MAGIC, version, kind, flags, 0, session & 0xFFFFFFFF, seq & 0xFFFFFFFF, source_time)
    body = _HEADER.pack(*header) + pts.tobytes()
    if wrist_pose is not None:
        body += np.asarray(wrist_pose, dtype="<f4").reshape(7).tobytes()
    body += _CRC.pack(zlib.crc32(body))
    return body if key is None else body + _tag(key, body)


def _tag(key: bytes, body: bytes) -> bytes:
    return hmac.new(key, body, hashlib.sha256).digest()


def load_key(path: str | Path | None = None, env: str = KEY_ENV) -> bytes | None:
    """The shared glove key: the bytes of the file `path` (surrounding whitespace stripped), else the
    environment variable `env` (UTF-8), else None (datagrams are not authenticated)."""
    if path is not None:
        try:
            key = Path(path).expanduser().read_bytes().strip()
        except OSError as exc:
            raise AnyDexRTError(
                f"Cannot read the glove key file {path} ({exc.strerror or exc}); fix --teleop.live_key_file."
            ) from None
        where = f"the key file {path}"
    elif os.environ.get(env):
        key, where = os.environ[env].strip().encode(), f"${env}"
    else:
        return None
    if len(key) < MIN_KEY_BYTES:
        raise AnyDexRTError(
            f"The glove key in {where} has {len(key)} bytes; use at least {MIN_KEY_BYTES} random bytes "
            "(e.g. `openssl rand -hex 32`)."
        )
    return key


def decode(data: bytes, key: bytes | None = None) -> Payload:
    """Parse a v1 or v2 datagram; raise `DatagramError` (kinds `truncated`, `magic`, `version`, `crc`, `kind`,
    `auth`). With `key`, only v2 datagrams whose tag verifies are accepted; without, a v2 tag is not checked."""
    if len(data) < _HEADER.size + _CRC.size:
        raise DatagramError(
            "truncated", f"datagram of {len(data)} bytes is shorter than the {_HEADER.size}-byte header"
        )
    magic, version, kind, flags, _, session, seq, source_time = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise DatagramError("magic", "datagram does not start with the ADXG magic")
    if version not in (VERSION, VERSION_SIGNED):
        raise DatagramError(
            "version", f"datagram version {version} is not supported (this receiver speaks {VERSION}, {VERSION_SIGNED})"
        )
    if key is not None and version != VERSION_SIGNED:
        raise DatagramError("auth", "unsigned datagram while a glove key is set; give the sender the same key")
    n = _POINTS.get(kind)
    if n is None:
        raise DatagramError("kind", f"unknown payload kind {kind}")
    size = _HEADER.size + n * 12 + (28 if flags & FLAG_WRIST_POSE else 0) + _CRC.size
    tag_size = TAG_SIZE if version == VERSION_SIGNED else 0
    if len(data) != size + tag_size:
        raise DatagramError("truncated", f"datagram of {len(data)} bytes, expected {size + tag_size}")
    (crc,) = _CRC.unpack_from(data, size - _CRC.size)
    if crc != zlib.crc32(data[: size - _CRC.size]):
        raise DatagramError("crc", "datagram checksum does not match")
    if key is not None and not hmac.compare_digest(data[size:], _tag(key, data[:size])):
        raise DatagramError("auth", "datagram tag does not verify: the sender does not hold the glove key")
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
