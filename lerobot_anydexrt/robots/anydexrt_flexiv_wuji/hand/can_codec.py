"""Frames of the CAN hand protocol (docs/can-protocol.md): pure encode / decode functions.

One CANopen node per joint, CiA-301 framing with CiA-402-style registers. The host driver and the
simulated device both build and parse frames only through this module, so they cannot disagree about
the wire format. Nothing here does I/O; `can.Message` is only a value.

- SDO (expedited, ≤ 4 data bytes): request 0x600+node, response 0x580+node; configuration and status.
- RPDO1 0x200+node: target position (int32, µrad), no answer.
- SYNC 0x080: every node (enabled or not) answers with TPDO1 0x180+node: actual position (int32, µrad)
  and statusword (uint16).
- EMCY 0x080+node: error code (uint16) and error register (uint8), sent by a node when it faults.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import can

# Function codes (COB-ID = function code + node id).
SYNC_ID = 0x080
EMCY_BASE = 0x080
TPDO1_BASE = 0x180
RPDO1_BASE = 0x200
SDO_RESPONSE_BASE = 0x580
SDO_REQUEST_BASE = 0x600

# SDO command specifiers (CiA 301 expedited transfers).
SDO_UPLOAD_REQUEST = 0x40
SDO_DOWNLOAD_RESPONSE = 0x60
SDO_ABORT = 0x80
# Expedited download (write) / upload (read) response per data size in bytes.
_DOWNLOAD_CS = {1: 0x2F, 2: 0x2B, 4: 0x23}
_UPLOAD_CS = {1: 0x4F, 2: 0x4B, 4: 0x43}
_SIZE_OF_CS = {cs: size for table in (_DOWNLOAD_CS, _UPLOAD_CS) for size, cs in table.items()}

# SDO abort codes the device uses.
ABORT_NO_OBJECT = 0x06020000
ABORT_READ_ONLY = 0x06010002
ABORT_VALUE_RANGE = 0x06090030

# Controlword commands and statusword bits (the hand's simplified CiA-402 state machine).
CONTROL_ENABLE = 0x0001
CONTROL_DISABLE = 0x0005
STATUS_ENABLED = 1 << 2
STATUS_FAULT = 1 << 3

# Positions travel as signed 32-bit integers in micro-radians.
COUNTS_PER_RAD = 1_000_000
MAX_NODE_ID = 127


@dataclass(frozen=True)
class Register:
    """One object-dictionary entry: index, subindex, wire format (struct code) and whether it is writable."""

    name: str
    index: int
    subindex: int
    fmt: str
    writable: bool

    @property
    def size(self) -> int:
        return struct.calcsize("<" + self.fmt)


CONTROLWORD = Register("controlword", 0x6040, 0, "H", True)
STATUSWORD = Register("statusword", 0x6041, 0, "H", False)
ERROR_CODE = Register("error code", 0x603F, 0, "H", False)
TARGET_POSITION = Register("target position", 0x607A, 0, "i", True)
ACTUAL_POSITION = Register("actual position", 0x6064, 0, "i", False)
REGISTERS: dict[tuple[int, int], Register] = {
    (r.index, r.subindex): r for r in (CONTROLWORD, STATUSWORD, ERROR_CODE, TARGET_POSITION, ACTUAL_POSITION)
}


class SdoAbortError(Exception):
    """The device refused an SDO request (decoded abort frame)."""

    def __init__(self, node: int, index: int, subindex: int, code: int) -> None:
        super().__init__(f"node {node} aborted the SDO transfer of 0x{index:04X}:{subindex:02X} with 0x{code:08X}")
        self.node, self.index, self.subindex, self.code = node, index, subindex, code


@dataclass(frozen=True)
class SdoRequest:
    """A decoded SDO request as the device sees it: a read when `data` is None, else a write of `data`."""

    node: int
    index: int
    subindex: int
    data: bytes | None


def _check_node(node: int) -> None:
    if not 1 <= node <= MAX_NODE_ID:
        raise ValueError(f"CANopen node id must be in 1..{MAX_NODE_ID}, got {node}")


def _frame(cob_id: int, data: bytes = b"") -> can.Message:
    return can.Message(arbitration_id=cob_id, data=data, is_extended_id=False)


def _node_of(msg: can.Message, base: int) -> int | None:
    """The node id when `msg` is a data frame with COB-ID `base + node`, else None."""
    if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
        return None
    node = msg.arbitration_id - base
    return node if 1 <= node <= MAX_NODE_ID else None


def encode_position(rad: float) -> int:
    """Radians -> int32 counts; refuses NaN / inf / out-of-range so no garbage reaches the wire."""
    if not math.isfinite(rad):
        raise ValueError(f"cannot encode a non-finite position {rad!r}")
    counts = round(rad * COUNTS_PER_RAD)
    if not -(2**31) <= counts < 2**31:
        raise ValueError(f"position {rad} rad does not fit the int32 register")
    return counts


def decode_position(counts: int) -> float:
    return counts / COUNTS_PER_RAD


def pack(register: Register, value: int) -> bytes:
    """The register's little-endian wire bytes for `value` (struct raises for values out of range)."""
    return struct.pack("<" + register.fmt, value)


def unpack(register: Register, data: bytes) -> int:
    return struct.unpack("<" + register.fmt, data[: register.size])[0]


# --- SDO: host side -------------------------------------------------------------------------------


def sdo_read(node: int, register: Register) -> can.Message:
    """Upload (read) request for `register` of `node`."""
    _check_node(node)
    return _frame(SDO_REQUEST_BASE + node, struct.pack("<BHB4x", SDO_UPLOAD_REQUEST, register.index, register.subindex))


def sdo_write(node: int, register: Register, value: int) -> can.Message:
    """Expedited download (write) request of `value` into `register` of `node`."""
    _check_node(node)
    payload = pack(register, value).ljust(4, b"\0")
    cs = _DOWNLOAD_CS[register.size]
    return _frame(SDO_REQUEST_BASE + node, struct.pack("<BHB", cs, register.index, register.subindex) + payload)


def decode_sdo_response(msg: can.Message, node: int, register: Register) -> int | None:
    """The value of a read response / 0 for a write confirmation from `node` about `register`.

    Returns None for any other frame (another node, another register, not an SDO response), so a late
    answer to an earlier request is skipped, never taken for this one. Raises `SdoAbortError` for an abort.
    """
    if _node_of(msg, SDO_RESPONSE_BASE) != node or len(msg.data) != 8:
        return None
    cs, index, subindex = struct.unpack_from("<BHB", msg.data)
    if (index, subindex) != (register.index, register.subindex):
        return None
    if cs == SDO_ABORT:
        raise SdoAbortError(node, index, subindex, struct.unpack_from("<I", msg.data, 4)[0])
    if cs == SDO_DOWNLOAD_RESPONSE:
        return 0
    if _SIZE_OF_CS.get(cs) == register.size and cs in _UPLOAD_CS.values():
        return unpack(register, bytes(msg.data[4:]))
    return None


# --- SDO: device side -----------------------------------------------------------------------------


def decode_sdo_request(msg: can.Message) -> SdoRequest | None:
    """A request addressed to some node (the device filters by its own ids), or None for other frames."""
    node = _node_of(msg, SDO_REQUEST_BASE)
    if node is None or len(msg.data) != 8:
        return None
    cs, index, subindex = struct.unpack_from("<BHB", msg.data)
    if cs == SDO_UPLOAD_REQUEST:
        return SdoRequest(node, index, subindex, None)
    size = _SIZE_OF_CS.get(cs)
    if size is None or cs not in _DOWNLOAD_CS.values():
        return None
    return SdoRequest(node, index, subindex, bytes(msg.data[4 : 4 + size]))


def sdo_read_response(node: int, register: Register, value: int) -> can.Message:
    _check_node(node)
    payload = pack(register, value).ljust(4, b"\0")
    cs = _UPLOAD_CS[register.size]
    return _frame(SDO_RESPONSE_BASE + node, struct.pack("<BHB", cs, register.index, register.subindex) + payload)


def sdo_write_response(node: int, register: Register) -> can.Message:
    _check_node(node)
    return _frame(
        SDO_RESPONSE_BASE + node, struct.pack("<BHB4x", SDO_DOWNLOAD_RESPONSE, register.index, register.subindex)
    )


def sdo_abort(node: int, index: int, subindex: int, code: int) -> can.Message:
    _check_node(node)
    return _frame(SDO_RESPONSE_BASE + node, struct.pack("<BHBI", SDO_ABORT, index, subindex, code))


# --- Process data, SYNC and emergencies -----------------------------------------------------------


def rpdo_target(node: int, rad: float) -> can.Message:
    """Target position for `node` (RPDO1, no answer)."""
    _check_node(node)
    return _frame(RPDO1_BASE + node, pack(TARGET_POSITION, encode_position(rad)))


def decode_rpdo_target(msg: can.Message) -> tuple[int, float] | None:
    node = _node_of(msg, RPDO1_BASE)
    if node is None or len(msg.data) != TARGET_POSITION.size:
        return None
    return node, decode_position(unpack(TARGET_POSITION, bytes(msg.data)))


def sync() -> can.Message:
    return _frame(SYNC_ID)


def is_sync(msg: can.Message) -> bool:
    return not msg.is_error_frame and not msg.is_extended_id and msg.arbitration_id == SYNC_ID and not msg.data


def tpdo_actual(node: int, rad: float, statusword: int) -> can.Message:
    """Actual position and statusword of `node` (TPDO1, the answer to SYNC)."""
    _check_node(node)
    return _frame(TPDO1_BASE + node, pack(ACTUAL_POSITION, encode_position(rad)) + pack(STATUSWORD, statusword))


def decode_tpdo_actual(msg: can.Message) -> tuple[int, float, int] | None:
    """(node, position rad, statusword), or None for any other frame."""
    node = _node_of(msg, TPDO1_BASE)
    if node is None or len(msg.data) != ACTUAL_POSITION.size + STATUSWORD.size:
        return None
    data = bytes(msg.data)
    counts = unpack(ACTUAL_POSITION, data)
    return node, decode_position(counts), unpack(STATUSWORD, data[ACTUAL_POSITION.size :])


def emcy(node: int, error_code: int, error_register: int = 1) -> can.Message:
    """Emergency frame (error code, error register, 5 reserved bytes)."""
    _check_node(node)
    return _frame(EMCY_BASE + node, struct.pack("<HB5x", error_code, error_register))


def decode_emcy(msg: can.Message) -> tuple[int, int] | None:
    """(node, error code) of an emergency frame, or None. An all-zero code means "error reset"."""
    node = _node_of(msg, EMCY_BASE)
    if node is None or len(msg.data) != 8:
        return None
    return node, struct.unpack_from("<H", msg.data)[0]
