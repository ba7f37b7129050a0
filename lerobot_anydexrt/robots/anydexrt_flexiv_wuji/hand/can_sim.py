"""A simulated CAN hand: one node per joint answering the protocol of docs/can-protocol.md.

It runs in a thread with its own python-can bus on the driver's channel (python-can's `virtual`
interface connects buses of one process; a real `vcan`/`socketcan` channel works too), and it parses
and builds frames only through `can_codec`, the same module the driver uses. Enabled joints follow
their targets with a first-order lag, targets are clamped to the joint limits like a real hand's
firmware does. Tests drive the faults a real bus produces: a silent device, an error frame, a joint
fault announced by an emergency frame.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import can
import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand import can_codec as codec

POLL_S = 0.002


@dataclass
class _Joint:
    lower: float
    upper: float
    position: float
    target: float
    enabled: bool = False
    error_code: int = 0

    @property
    def statusword(self) -> int:
        return (codec.STATUS_ENABLED if self.enabled else 0) | (codec.STATUS_FAULT if self.error_code else 0)


class SimulatedCanHand(threading.Thread):
    """The device side; `start()` it, talk to it on `channel`, `close()` it."""

    def __init__(
        self,
        channel: str,
        node_ids: Sequence[int],
        lower: np.ndarray,
        upper: np.ndarray,
        start: np.ndarray,
        time_constant_s: float = 0.02,
        interface: str = "virtual",
    ) -> None:
        super().__init__(name=f"simulated-can-hand-{channel}", daemon=True)
        self._bus = can.Bus(interface=interface, channel=channel)
        start = np.clip(start, lower, upper)
        self._joints = {
            node: _Joint(float(lo), float(hi), float(q), float(q))
            for node, lo, hi, q in zip(node_ids, lower, upper, start, strict=True)
        }
        self._tau = time_constant_s
        self._lock = threading.Lock()
        self._halt = threading.Event()
        self._silent = threading.Event()
        self._outbox: list[can.Message] = []
        self._time = time.monotonic()
        self._loss_rate, self._drop_next = 0.0, 0
        self._loss_rng = np.random.default_rng(0)
        self.replies_dropped = 0

    # --- test controls ------------------------------------------------------------------------------

    def positions(self) -> np.ndarray:
        with self._lock:
            return np.array([joint.position for joint in self._joints.values()])

    def enabled(self) -> list[bool]:
        with self._lock:
            return [joint.enabled for joint in self._joints.values()]

    def set_silent(self, silent: bool) -> None:
        """A silent device receives everything and answers nothing (unplugged, powered off, wrong bitrate)."""
        (self._silent.set if silent else self._silent.clear)()

    def set_reply_loss(self, rate: float, seed: int = 0) -> None:
        """Lose each reply (SDO answer, TPDO) with probability `rate`, as a noisy bus does."""
        with self._lock:
            self._loss_rate, self._loss_rng = rate, np.random.default_rng(seed)

    def drop_replies(self, n: int) -> None:
        """Lose the next `n` replies."""
        with self._lock:
            self._drop_next = n

    def _lose(self, reply: can.Message) -> bool:
        if self._drop_next > 0:
            self._drop_next -= 1
        elif not (self._loss_rate and self._loss_rng.random() < self._loss_rate):
            return False
        self.replies_dropped += 1
        return True

    def inject_fault(self, node: int, error_code: int) -> None:
        """Put one joint into fault: it disables, reports the fault bit and sends an emergency frame."""
        with self._lock:
            joint = self._joints[node]
            joint.error_code, joint.enabled = error_code, False
            self._outbox.append(codec.emcy(node, error_code))

    def send_error_frame(self) -> None:
        with self._lock:
            self._outbox.append(can.Message(is_error_frame=True))

    def close(self) -> None:
        self._halt.set()
        if self.is_alive():
            self.join(timeout=2.0)
        self._bus.shutdown()

    # --- device loop --------------------------------------------------------------------------------

    def run(self) -> None:
        while not self._halt.is_set():
            msg = self._bus.recv(timeout=POLL_S)
            with self._lock:
                self._advance()
                replies = self._outbox
                self._outbox = []
                if msg is not None and not self._silent.is_set():
                    replies.extend(r for r in self._answer(msg) if not self._lose(r))
            for reply in replies:
                self._bus.send(reply)

    def _advance(self) -> None:
        now = time.monotonic()
        alpha = 1.0 - np.exp(-(now - self._time) / self._tau)
        self._time = now
        for joint in self._joints.values():
            if joint.enabled:
                joint.position += alpha * (joint.target - joint.position)

    def _answer(self, msg: can.Message) -> list[can.Message]:
        if codec.is_sync(msg):
            return [codec.tpdo_actual(node, j.position, j.statusword) for node, j in self._joints.items()]
        target = codec.decode_rpdo_target(msg)
        if target is not None and target[0] in self._joints:
            joint = self._joints[target[0]]
            if joint.enabled:
                joint.target = float(np.clip(target[1], joint.lower, joint.upper))
            return []
        request = codec.decode_sdo_request(msg)
        if request is None or request.node not in self._joints:
            return []
        return [self._answer_sdo(request)]

    def _answer_sdo(self, request: codec.SdoRequest) -> can.Message:
        node, joint = request.node, self._joints[request.node]
        register = codec.REGISTERS.get((request.index, request.subindex))
        if register is None:
            return codec.sdo_abort(node, request.index, request.subindex, codec.ABORT_NO_OBJECT)
        if request.data is None:
            return codec.sdo_read_response(node, register, self._value(joint, register))
        if not register.writable:
            return codec.sdo_abort(node, request.index, request.subindex, codec.ABORT_READ_ONLY)
        value = codec.unpack(register, request.data)
        if register is codec.CONTROLWORD:
            if value not in (codec.CONTROL_ENABLE, codec.CONTROL_DISABLE):
                return codec.sdo_abort(node, request.index, request.subindex, codec.ABORT_VALUE_RANGE)
            joint.enabled = value == codec.CONTROL_ENABLE and not joint.error_code
        else:
            joint.target = float(np.clip(codec.decode_position(value), joint.lower, joint.upper))
        return codec.sdo_write_response(node, register)

    @staticmethod
    def _value(joint: _Joint, register: codec.Register) -> int:
        if register is codec.STATUSWORD:
            return joint.statusword
        if register is codec.ERROR_CODE:
            return joint.error_code
        if register is codec.CONTROLWORD:
            return codec.CONTROL_ENABLE if joint.enabled else codec.CONTROL_DISABLE
        position = joint.target if register is codec.TARGET_POSITION else joint.position
        return codec.encode_position(position)
