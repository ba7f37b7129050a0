"""Live glove: a receiver thread for datagrams from a MANUS SDK client on localhost.

The thread keeps only the newest frame (a late frame is worth nothing to a teleop loop), never
blocks the caller, and drops duplicate or out-of-order datagrams by sequence number. Every bad
datagram is counted in the shared `FaultLog` and dropped, so garbage never reaches retargeting.
Transports: UDP (built in) or a ZMQ SUB socket (optional `pyzmq`, for GeoRT / Bidex publishers).
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections.abc import Callable

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.faults import FaultLog

from .base import Clock, GloveSource
from .frame import GloveFrame, frame_fault
from .protocol import DECODERS, MAX_DATAGRAM, DatagramError, Payload

logger = logging.getLogger("lerobot_anydexrt.teleop")
_SEQ_MOD = 1 << 32
_POLL_S = 0.05


def is_newer(seq: int, last: int) -> bool:
    """Serial-number order on 32-bit sequence numbers (RFC 1982), so a wrap is not a reorder."""
    return 0 < (seq - last) % _SEQ_MOD < _SEQ_MOD // 2


class LiveGlove(GloveSource):
    """Receives `fmt` messages (`anydexrt`, `geort`, `bidex`) on `host:port` over `transport`."""

    def __init__(
        self,
        port: int,
        *,
        host: str = "127.0.0.1",
        fmt: str = "anydexrt",
        transport: str = "udp",
        faults: FaultLog | None = None,
        clock: Clock = time.monotonic,
    ) -> None:
        super().__init__(clock)
        if fmt not in DECODERS:
            raise HardwareError(f"Unknown live glove format {fmt!r}; use one of {', '.join(DECODERS)}.")
        if transport not in ("udp", "zmq"):
            raise HardwareError(f"Unknown live glove transport {transport!r}; use udp or zmq.")
        self.host, self.port, self.fmt, self.transport = host, port, fmt, transport
        self.faults = faults or FaultLog(logger, "live glove")
        self._decode: Callable[[bytes], Payload] = DECODERS[fmt]
        self._lock = threading.Lock()
        self._latest: GloveFrame | None = None
        self._session: int | None = None
        self._last_seq: int | None = None
        self._received = 0
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self._recv: Callable[[], bytes | None] | None = None
        self._close: Callable[[], None] | None = None

    def start(self) -> None:
        if self._thread is not None:
            return
        self._recv, self._close = self._open_udp() if self.transport == "udp" else self._open_zmq()
        self._halt.clear()
        self._thread = threading.Thread(target=self._run, name="anydexrt-glove-rx", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        if self._thread is None:
            return
        self._halt.set()
        self._thread.join(timeout=1.0)
        self._thread = None
        if self._close is not None:
            self._close()

    def latest(self) -> GloveFrame | None:
        with self._lock:
            return self._latest

    def _open_udp(self) -> tuple[Callable[[], bytes | None], Callable[[], None]]:
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((self.host, self.port))
        except OSError as exc:
            sock.close()
            raise HardwareError(
                f"Cannot listen for the glove on UDP {self.host}:{self.port} ({exc.strerror}); pick a free --teleop.live_port."
            ) from exc
        sock.settimeout(_POLL_S)
        self.port = sock.getsockname()[1]  # the port actually bound when 0 asked for any

        def recv() -> bytes | None:
            try:
                return sock.recv(max(MAX_DATAGRAM, 4096) + 1)
            except TimeoutError:
                return None

        return recv, sock.close

    def _open_zmq(self) -> tuple[Callable[[], bytes | None], Callable[[], None]]:
        try:
            import zmq
        except ImportError as exc:
            raise HardwareError(
                "The zmq glove transport needs pyzmq: pip install 'lerobot_teleoperator_anydexrt[zmq]'."
            ) from exc
        ctx = zmq.Context.instance()
        sub = ctx.socket(zmq.SUB)
        sub.setsockopt(zmq.SUBSCRIBE, b"")
        sub.setsockopt(zmq.CONFLATE, 1)  # keep only the newest message
        sub.setsockopt(zmq.RCVTIMEO, int(_POLL_S * 1000))
        sub.connect(f"tcp://{self.host}:{self.port}")

        def recv() -> bytes | None:
            try:
                return sub.recv()
            except zmq.Again:
                return None

        return recv, lambda: sub.close(linger=0)

    def _run(self) -> None:
        assert self._recv is not None
        while not self._halt.is_set():
            data = self._recv()
            if data is not None:
                self._ingest(data, self.clock())

    def _ingest(self, data: bytes, host_time: float) -> None:
        """Decode, validate and order one message; keep it only when it is the newest valid one."""
        try:
            payload = self._decode(data)
        except DatagramError as exc:
            self.faults.report(f"glove.datagram.{exc.kind}", str(exc))
            return
        fault = frame_fault(payload.points, payload.wrist_pose)
        if fault is not None:
            self.faults.report(f"glove.{fault}", "live frame rejected")
            return
        self._received += 1
        seq = payload.seq if payload.seq is not None else self._received
        if payload.session is not None and payload.session != self._session:
            self._session, self._last_seq = payload.session, None  # a restarted sender starts a new count
        if self._last_seq is not None and not is_newer(seq, self._last_seq):
            kind = "duplicate" if seq == self._last_seq else "out_of_order"
            self.faults.report(f"glove.{kind}", f"sequence {seq} after {self._last_seq}")
            return
        self._last_seq = seq
        source_time = payload.source_time if payload.source_time is not None else host_time
        side = None if payload.left_hand is None else "left" if payload.left_hand else "right"
        frame = GloveFrame(host_time, source_time, seq, payload.points, payload.wrist_pose, side)
        with self._lock:
            self._latest = frame
