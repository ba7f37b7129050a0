"""Host side of the CAN hand protocol: enable, stream targets, read positions, disable (python-can).

One node per joint (docs/can-protocol.md). Every request has a deadline; a lost reply is asked for again
up to `retries` times (a busy bus drops a frame now and then, which is not a fault), and a position round
a joint still misses reports its last position, for at most `retries` rounds in a row. `retries + 1`
lost replies (or missed rounds) in a row, an SDO abort, a CAN error frame, an emergency frame or a joint
reporting a fault become a `HardwareError` naming the node, and the frame that caused it is never turned into a command.
Targets are encoded for all joints before the first frame is sent, so a bad value cannot leave the hand
half-commanded.

The bus is passed in as a factory (`open_bus`) so that constructing the driver does no I/O; the driver
owns the bus it opens and shuts it down in `close()`. Works with any python-can interface: socketcan,
pcan, or `virtual` (what the tests and the simulated device use).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

import can
import numpy as np

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand import can_codec as codec

# Disabling a joint is what makes the hand safe: on close it is asked for this many times before giving up.
DISABLE_RETRIES = 10


class CanHand:
    """CAN hand backend; see the module docstring."""

    def __init__(
        self,
        open_bus: Callable[[], can.BusABC],
        joint_names: Sequence[str],
        node_ids: Sequence[int],
        timeout_s: float,
        clock: Callable[[], float] = time.monotonic,
        retries: int = 2,
    ) -> None:
        if len(node_ids) != len(joint_names):
            raise HardwareError(
                f"can_node_ids lists {len(node_ids)} nodes but the hand has {len(joint_names)} joints; "
                "give one node id per joint or leave can_node_ids empty."
            )
        self._open_bus = open_bus
        self._joint_of = dict(zip(node_ids, joint_names, strict=True))
        self._nodes = list(node_ids)
        self._timeout_s = timeout_s
        self._clock = clock
        self._retries = retries
        self.lost_replies = 0  # replies asked for again (each one a lost frame, none a fault)
        self._last: dict[int, float] = {}  # each node's last reported position
        self._missed = dict.fromkeys(self._nodes, 0)  # SYNC rounds in a row a node missed
        self._bus: can.BusABC | None = None

    def connect(self) -> None:
        try:
            self._bus = self._open_bus()
        except (can.CanError, OSError, ValueError, ImportError) as exc:
            raise HardwareError(
                f"Cannot open the CAN bus ({type(exc).__name__}: {exc}); check --robot.can_interface, "
                "--robot.can_channel and that the interface is up."
            ) from exc
        for node in self._nodes:
            self._check_no_fault(node, self._read(node, codec.STATUSWORD))
        for node in self._nodes:  # hold the present pose, so enabling does not move anything
            actual = self._read(node, codec.ACTUAL_POSITION)
            self._last[node] = codec.decode_position(actual)
            self._write(node, codec.TARGET_POSITION, actual)
        for node in self._nodes:
            self._write(node, codec.CONTROLWORD, codec.CONTROL_ENABLE)
        for node in self._nodes:
            status = self._read(node, codec.STATUSWORD)
            self._check_no_fault(node, status)
            if not status & codec.STATUS_ENABLED:
                raise HardwareError(
                    f"CAN node {node} ({self._joint_of[node]}) did not enable (statusword 0x{status:04X}); "
                    "check the joint's power stage and its error code."
                )

    def read(self) -> np.ndarray:
        """Positions from one SYNC round: every node must answer before the deadline."""
        self._drain()
        self._send(codec.sync())
        positions: dict[int, float] = {}
        deadline, attempts = self._clock() + self._timeout_s, 1
        while len(positions) < len(self._nodes):
            msg = self._recv(deadline)
            if msg is None:
                silent = [node for node in self._nodes if node not in positions]
                self.lost_replies += len(silent)
                if attempts <= self._retries:  # every node answers a SYNC again: the missing ones fill in
                    self._send(codec.sync())
                    deadline, attempts = self._clock() + self._timeout_s, attempts + 1
                    continue
                if all(node in self._last and self._missed[node] < self._retries for node in silent):
                    for node in silent:  # a round missed: its last position, at most `retries` rounds in a row
                        self._missed[node] += 1
                        positions[node] = self._last[node]
                    break
                raise HardwareError(
                    f"CAN nodes {silent} did not answer {attempts} SYNCs within {self._timeout_s * 1e3:.0f} ms each, "
                    f"{self._retries + 1} rounds in a row; check the hand's power, wiring, bitrate and "
                    "--robot.can_node_ids."
                )
            decoded = codec.decode_tpdo_actual(msg)
            if decoded is not None and decoded[0] in self._joint_of:
                node, position, status = decoded
                self._check_no_fault(node, status)
                positions[node] = position
                self._missed[node] = 0
        self._last.update(positions)
        return np.array([positions[node] for node in self._nodes])

    def send(self, q: np.ndarray) -> None:
        frames = [codec.rpdo_target(node, float(value)) for node, value in zip(self._nodes, q, strict=True)]
        self._drain()
        for frame in frames:
            self._send(frame)

    def close(self, disable_joints: bool = True) -> None:
        """Disable every joint by default (trying all even if one fails), then release the bus."""
        if self._bus is None:
            return
        failures: list[str] = []
        try:
            while self._poll(0.0) is not None:  # the fault that brought us here is already reported
                pass
            for node in self._nodes if disable_joints else ():
                try:
                    self._write(node, codec.CONTROLWORD, codec.CONTROL_DISABLE, retries=DISABLE_RETRIES)
                except HardwareError as exc:
                    failures.append(str(exc))
        finally:
            bus, self._bus = self._bus, None
            bus.shutdown()
        if failures:
            raise HardwareError(
                f"Could not disable {len(failures)} CAN joint(s), first: {failures[0]} Switch the hand's power off."
            )

    # --- requests ---------------------------------------------------------------------------------

    def _read(self, node: int, register: codec.Register) -> int:
        return self._request(node, register, codec.sdo_read(node, register))

    def _write(self, node: int, register: codec.Register, value: int, retries: int | None = None) -> None:
        self._request(node, register, codec.sdo_write(node, register, value), retries)

    def _request(self, node: int, register: codec.Register, request: can.Message, retries: int | None = None) -> int:
        retries = self._retries if retries is None else max(retries, self._retries)
        self._drain()  # a late answer to an earlier attempt must not answer this request
        self._send(request)
        deadline, attempts = self._clock() + self._timeout_s, 1
        while True:
            msg = self._recv(deadline)
            if msg is None:
                if attempts <= retries:  # reads and writes are idempotent: ask again
                    self.lost_replies += 1
                    self._send(request)
                    deadline, attempts = self._clock() + self._timeout_s, attempts + 1
                    continue
                raise HardwareError(
                    f"CAN node {node} ({self._joint_of[node]}) did not answer the {register.name} request "
                    f"{attempts} times within {self._timeout_s * 1e3:.0f} ms each; check the hand's power, wiring, "
                    "bitrate and --robot.can_node_ids."
                )
            try:
                value = codec.decode_sdo_response(msg, node, register)
            except codec.SdoAbortError as exc:
                raise HardwareError(
                    f"CAN node {node} ({self._joint_of[node]}) refused the {register.name} request ({exc}); "
                    "check that the device speaks the protocol of docs/can-protocol.md."
                ) from exc
            if value is not None:
                return value

    def _check_no_fault(self, node: int, status: int) -> None:
        if status & codec.STATUS_FAULT:
            code = self._read(node, codec.ERROR_CODE)
            raise HardwareError(
                f"CAN joint {self._joint_of[node]} (node {node}) is in fault, error code 0x{code:04X}; "
                "clear the fault on the hand (or power-cycle it) and connect again."
            )

    # --- bus access -------------------------------------------------------------------------------

    def _active_bus(self) -> can.BusABC:
        if self._bus is None:
            raise HardwareError("The CAN hand is not connected; call connect() first.")
        return self._bus

    def _send(self, msg: can.Message) -> None:
        try:
            self._active_bus().send(msg, timeout=self._timeout_s)
        except can.CanError as exc:
            raise HardwareError(
                f"Sending on the CAN bus failed ({exc}); check the wiring, termination and bitrate."
            ) from exc

    def _poll(self, timeout: float) -> can.Message | None:
        try:
            return self._active_bus().recv(timeout=timeout)
        except can.CanError as exc:
            raise HardwareError(f"Receiving on the CAN bus failed ({exc}); check the CAN interface.") from exc

    def _recv(self, deadline: float) -> can.Message | None:
        """The next frame before `deadline` (None on timeout), raising for error and emergency frames."""
        remaining = deadline - self._clock()
        msg = self._poll(remaining) if remaining > 0 else None
        if msg is not None:
            self._raise_for_fault_frame(msg)
        return msg

    def _drain(self) -> None:
        """Handle frames that arrived between requests (emergencies, error frames); drop stale answers."""
        while (msg := self._poll(0.0)) is not None:
            self._raise_for_fault_frame(msg)

    def _raise_for_fault_frame(self, msg: can.Message) -> None:
        if msg.is_error_frame:
            raise HardwareError(
                "A CAN error frame was received (bus errors); check the wiring, termination and bitrate, "
                "then reconnect the robot."
            )
        emergency = codec.decode_emcy(msg)
        if emergency is not None and emergency[0] in self._joint_of and emergency[1] != 0:
            node, code = emergency
            raise HardwareError(
                f"CAN joint {self._joint_of[node]} (node {node}) sent an emergency, error code 0x{code:04X}; "
                "clear the fault on the hand (or power-cycle it) and reconnect the robot."
            )
