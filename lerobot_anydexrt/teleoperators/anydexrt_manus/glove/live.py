"""Live glove: a receiver thread for datagrams from a MANUS SDK client on localhost.

The thread keeps only the newest frame (a late frame is worth nothing to a teleop loop), never
blocks the caller, obeys one source at a time (`session.StreamOwner`: sender address and session id)
and drops duplicate or out-of-order datagrams by sequence number. With a shared key only signed
datagrams are accepted (`protocol.decode`). Every bad datagram is counted in the shared `FaultLog` and
dropped, so garbage never reaches retargeting. Transports: UDP (built in) or a ZMQ SUB socket
(optional `pyzmq`, for GeoRT / Bidex publishers).
"""

from __future__ import annotations

import functools
import ipaddress
import logging
import socket
import threading
import time
from collections.abc import Callable, Hashable

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.faults import FaultLog

from .base import Clock, GloveSource
from .frame import GloveFrame, frame_fault
from .protocol import DECODERS, MAX_DATAGRAM, DatagramError, Payload, decode
from .session import StreamOwner, is_newer

__all__ = ["LiveGlove", "is_loopback", "is_newer"]

logger = logging.getLogger("lerobot_anydexrt.teleop")
_POLL_S = 0.05
# A silent owner is replaced after this long: beyond the teleoperator's default stop timeout (0.5 s).
TAKEOVER_AFTER_S = 1.0
Received = tuple[bytes, Hashable] | None


def is_loopback(host: str) -> bool:
    """Whether `host` resolves to a loopback address only (nobody else on the network can send to it)."""
    try:
        return ipaddress.ip_address(socket.gethostbyname(host)).is_loopback
    except (OSError, ValueError):
        return False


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
        key: bytes | None = None,
        takeover_after_s: float = TAKEOVER_AFTER_S,
    ) -> None:
        super().__init__(clock)
        if fmt not in DECODERS:
            raise HardwareError(f"Unknown live glove format {fmt!r}; use one of {', '.join(DECODERS)}.")
        if transport not in ("udp", "zmq"):
            raise HardwareError(f"Unknown live glove transport {transport!r}; use udp or zmq.")
        if key is not None and fmt != "anydexrt":
            raise HardwareError(f"A glove key authenticates only the anydexrt datagram, not {fmt!r}; drop the key.")
        self.host, self.port, self.fmt, self.transport = host, port, fmt, transport
        self.faults = faults or FaultLog(logger, "live glove")
        self._decode: Callable[[bytes], Payload] = functools.partial(decode, key=key) if key else DECODERS[fmt]
        self.authenticated = key is not None
        self.owner = StreamOwner(takeover_after_s, self.faults)
        self._lock = threading.Lock()
        self._latest: GloveFrame | None = None
        self._received = 0
        self._halt = threading.Event()
        self._thread: threading.Thread | None = None
        self._recv: Callable[[], Received] | None = None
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

    def _open_udp(self) -> tuple[Callable[[], Received], Callable[[], None]]:
        if not is_loopback(self.host):
            logger.warning(
                "The live glove listens on %s: any host on that network can send glove frames%s.",
                self.host,
                ""
                if self.authenticated
                else "; set --teleop.live_key_file (or $ANYDEXRT_GLOVE_KEY) to accept signed ones only",
            )
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            sock.bind((self.host, self.port))
        except OSError as exc:
            sock.close()
            raise HardwareError(
                f"Cannot listen for the glove on UDP {self.host}:{self.port} ({exc.strerror}); pick a free "
                "--teleop.live_port."
            ) from exc
        sock.settimeout(_POLL_S)
        self.port = sock.getsockname()[1]  # the port actually bound when 0 asked for any

        def recv() -> Received:
            try:
                return sock.recvfrom(max(MAX_DATAGRAM, 4096) + 1)
            except TimeoutError:
                return None

        return recv, sock.close

    def _open_zmq(self) -> tuple[Callable[[], Received], Callable[[], None]]:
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

        endpoint = f"tcp://{self.host}:{self.port}"

        def recv() -> Received:
            try:
                return sub.recv(), endpoint  # the publisher we connected to is the only source
            except zmq.Again:
                return None

        return recv, lambda: sub.close(linger=0)

    def _run(self) -> None:
        assert self._recv is not None
        while not self._halt.is_set():
            received = self._recv()
            if received is not None:
                self._ingest(received[0], self.clock(), received[1])

    def _ingest(self, data: bytes, host_time: float, address: Hashable = None) -> None:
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
        if not self.owner.admit((address, payload.session), seq, host_time):
            return
        source_time = payload.source_time if payload.source_time is not None else host_time
        side = None if payload.left_hand is None else "left" if payload.left_hand else "right"
        frame = GloveFrame(host_time, source_time, seq, payload.points, payload.wrist_pose, self.owner.epoch, side)
        with self._lock:
            self._latest = frame
