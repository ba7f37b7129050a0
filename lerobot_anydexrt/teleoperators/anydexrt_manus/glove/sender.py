"""A glove client for the simulated operator that speaks the v1 datagram (docs/glove-protocol.md).

It is what a MANUS SDK client does, minus the glove: the end-to-end test of `--teleop.glove=live`,
and a reference for writing the real sender.

    python -m lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sender --port 9870 --seconds 10 [--key-file K]

With a key (`--key-file`, else $ANYDEXRT_GLOVE_KEY) it signs every datagram (version 2).
"""

from __future__ import annotations

import argparse
import os
import socket
import time

from lerobot_anydexrt.errors import AnyDexRTError

from .protocol import encode, load_key
from .sim import SimGlove


def send(
    host: str,
    port: int,
    rate: float,
    seconds: float,
    seed: int,
    fingertips: bool = False,
    key: bytes | None = None,
) -> int:
    """Stream the simulated operator to host:port for `seconds` (signed with `key`); returns the datagrams sent."""
    glove = SimGlove(rate=rate, seed=seed)
    session = int.from_bytes(os.urandom(4), "little")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    glove.start()
    sent, last_seq, deadline = 0, None, time.monotonic() + seconds
    try:
        while time.monotonic() < deadline:
            frame = glove.latest()
            if frame is not None and frame.seq != last_seq:
                points = frame.fingertips if fingertips else frame.points
                datagram = encode(points, session=session, seq=frame.seq, source_time=frame.source_time, key=key)
                sock.sendto(datagram, (host, port))
                sent, last_seq = sent + 1, frame.seq
            time.sleep(0.25 / rate)
    finally:
        sock.close()
    return sent


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description="Send the simulated operator's glove stream as ADXG v1 datagrams.")
    parser.add_argument("--host", default="127.0.0.1", help="receiver address (default 127.0.0.1)")
    parser.add_argument("--port", type=int, default=9870, help="receiver UDP port (default 9870, --teleop.live_port)")
    parser.add_argument("--rate", type=float, default=100.0, help="glove rate in Hz (default 100)")
    parser.add_argument("--seconds", type=float, default=60.0, help="how long to send (default 60)")
    parser.add_argument("--seed", type=int, default=0, help="simulated operator seed (default 0)")
    parser.add_argument("--fingertips", action="store_true", help="send 5 fingertips instead of 21 keypoints")
    parser.add_argument("--key-file", help="file holding the shared glove key (default: $ANYDEXRT_GLOVE_KEY, if set)")
    args = parser.parse_args(argv)
    try:
        key = load_key(args.key_file)
    except AnyDexRTError as exc:
        parser.exit(2, f"error: {exc}\n")
    n = send(args.host, args.port, args.rate, args.seconds, args.seed, args.fingertips, key)
    print(f"sent {n} datagrams to {args.host}:{args.port}")


if __name__ == "__main__":
    main()
