"""Live UDP glove on 127.0.0.1: end to end with the shipped sender, and every datagram fault injected."""

import logging
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from lerobot_anydexrt.errors import HardwareError
from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.live import LiveGlove, is_newer
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.protocol import encode

KP = np.random.default_rng(0).uniform(-0.05, 0.15, (21, 3))


@pytest.fixture
def glove():
    g = LiveGlove(0, faults=FaultLog(logging.getLogger("test"), "test"))
    g.start()
    yield g
    g.stop()


@pytest.fixture
def tx():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    yield s
    s.close()


def _send(tx, glove, *datagrams, settle=0.15):
    for d in datagrams:
        tx.sendto(d, ("127.0.0.1", glove.port))
    time.sleep(settle)


def _dg(seq, session=1, points=KP, t=None):
    return encode(points, session=session, seq=seq, source_time=float(seq) if t is None else t)


def test_sender_end_to_end():
    glove = LiveGlove(0)
    glove.start()
    try:
        cmd = [
            sys.executable,
            "-m",
            "lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sender",
            "--port",
            str(glove.port),
            "--seconds",
            "1.0",
            "--rate",
            "100",
        ]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        sent = int(out.stdout.split()[1])
        frame = glove.latest()
        assert sent >= 50 and frame is not None
        assert frame.points.shape == (21, 3) and frame.seq >= sent - 1
        assert glove.faults.counts() == {}
    finally:
        glove.stop()


def test_newest_frame_wins_and_stale_ones_are_dropped(glove, tx):
    _send(tx, glove, _dg(5), _dg(6))
    assert glove.latest().seq == 6
    _send(tx, glove, _dg(6), _dg(4))
    assert glove.latest().seq == 6
    assert glove.faults.count("glove.duplicate") == 1 and glove.faults.count("glove.out_of_order") == 1


def test_another_source_is_a_counted_fault_and_never_obeyed(glove, tx):
    _send(tx, glove, _dg(1, session=1))
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)  # another process: another address
    try:
        for k in range(50):
            other.sendto(_dg(1000 + k, session=7 + k), ("127.0.0.1", glove.port))
            tx.sendto(_dg(1000 + k, session=2), ("127.0.0.1", glove.port))  # the owner's address, a new session
        time.sleep(0.2)
    finally:
        other.close()
    assert glove.latest().seq == 1 and glove.latest().stream == 1
    assert glove.faults.count("glove.foreign") == 100


def test_a_restarted_sender_takes_over_only_after_the_owner_fell_silent(tx):
    glove = LiveGlove(0, takeover_after_s=0.3, faults=FaultLog(logging.getLogger("test"), "test"))
    glove.start()
    try:
        _send(tx, glove, _dg(100, session=1), _dg(0, session=2))  # no silent reset of the ordering
        assert glove.latest().seq == 100 and glove.faults.count("glove.foreign") == 1
        time.sleep(0.35)
        _send(tx, glove, _dg(0, session=2), _dg(101, session=1))
        assert (glove.latest().seq, glove.latest().stream) == (0, 2)  # a new stream: the teleop re-engages
        assert glove.faults.count("glove.takeover") == 1 and glove.faults.count("glove.foreign") == 2
    finally:
        glove.stop()


KEY = b"a-shared-glove-key-of-32-bytes!!"


def test_with_a_key_only_signed_datagrams_drive_the_glove(tx):
    glove = LiveGlove(0, key=KEY, faults=FaultLog(logging.getLogger("test"), "test"))
    glove.start()
    try:
        signed = encode(KP, session=1, seq=5, source_time=0.0, key=KEY)
        _send(tx, glove, _dg(1), encode(KP, session=1, seq=2, source_time=0.0, key=b"not-the-key-0123456"))
        assert glove.latest() is None and glove.faults.count("glove.datagram.auth") == 2
        _send(tx, glove, signed)
        assert glove.latest().seq == 5
    finally:
        glove.stop()


def test_signed_sender_end_to_end(tmp_path):
    (tmp_path / "key").write_bytes(KEY)
    glove = LiveGlove(0, key=KEY)
    glove.start()
    try:
        cmd = [sys.executable, "-m", "lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sender"]
        cmd += ["--port", str(glove.port), "--seconds", "0.5", "--key-file", str(tmp_path / "key")]
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
        assert glove.latest() is not None and glove.faults.counts() == {}
    finally:
        glove.stop()


def test_listening_beyond_loopback_warns(caplog):
    glove = LiveGlove(0, host="0.0.0.0")
    with caplog.at_level(logging.WARNING, logger="lerobot_anydexrt.teleop"):
        glove.start()
    glove.stop()
    assert "any host on that network" in caplog.text and "live_key_file" in caplog.text
    caplog.clear()
    quiet = LiveGlove(0)
    with caplog.at_level(logging.WARNING, logger="lerobot_anydexrt.teleop"):
        quiet.start()
    quiet.stop()
    assert caplog.text == ""


def test_sequence_wraps_without_a_reorder():
    assert is_newer(0, 2**32 - 1) and not is_newer(2**32 - 1, 0) and not is_newer(3, 3)


@pytest.mark.parametrize(
    "bad, kind",
    [
        (b"garbage!", "glove.datagram.truncated"),
        (b"\x00" * 308, "glove.datagram.magic"),
        (_dg(9)[:-5], "glove.datagram.truncated"),
        (_dg(9)[:40] + b"\x00" + _dg(9)[41:], "glove.datagram.crc"),
        (_dg(9, points=np.full((21, 3), np.nan)), "glove.nan"),
        (_dg(9, points=KP * 1000), "glove.range"),
    ],
)
def test_bad_datagrams_are_counted_and_never_replace_a_good_frame(glove, tx, bad, kind):
    _send(tx, glove, _dg(1), bad, bad)
    frame = glove.latest()
    assert frame.seq == 1 and np.all(np.isfinite(frame.points))
    assert glove.faults.count(kind) == 2


def test_latest_never_blocks(glove):
    t0 = time.perf_counter()
    for _ in range(1000):
        glove.latest()
        glove.age()
    assert time.perf_counter() - t0 < 0.1
    assert glove.latest() is None and glove.age() == float("inf")


def test_geort_format_over_udp_counts_its_own_sequence(tx):
    glove = LiveGlove(0, fmt="geort")
    glove.start()
    try:
        _send(tx, glove, KP.astype(np.float32).tobytes(), KP.astype(np.float32).tobytes())
        assert glove.latest().seq == 2
    finally:
        glove.stop()


def test_busy_port_gives_a_clear_error(glove):
    other = LiveGlove(glove.port)
    with pytest.raises(HardwareError, match="live_port"):
        other.start()


def test_zmq_transport_without_pyzmq_names_the_extra():
    try:
        import zmq  # noqa: F401
    except ImportError:
        with pytest.raises(HardwareError, match=r"\[zmq\]"):
            LiveGlove(0, transport="zmq").start()
    else:
        pytest.skip("pyzmq is installed")


def test_unknown_format_is_rejected():
    with pytest.raises(HardwareError, match="geort"):
        LiveGlove(0, fmt="json")
