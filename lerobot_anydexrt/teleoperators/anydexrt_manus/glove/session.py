"""Who may drive the hand over the live glove stream: one source (sender address and session id) at a time.

The first trusted datagram pins its source; from then on a datagram from any other address or session is a
counted fault (`glove.foreign`) and is dropped, never obeyed. A new owner (a restarted sender, which picks a
new session id) is accepted only after the pinned one has been silent for `takeover_after_s`, which is
longer than the teleoperator's stop timeout: the robot has stopped by then and re-engages under the engage
gate. The takeover is counted (`glove.takeover`) and numbered (`epoch`), so the teleoperator sees it.
Ordering is by sequence number within the pinned session (`is_newer`).
"""

from __future__ import annotations

from collections.abc import Hashable

from lerobot_anydexrt.faults import FaultLog

_SEQ_MOD = 1 << 32


def is_newer(seq: int, last: int) -> bool:
    """Serial-number order on 32-bit sequence numbers (RFC 1982), so a wrap is not a reorder."""
    return 0 < (seq - last) % _SEQ_MOD < _SEQ_MOD // 2


class StreamOwner:
    """Admits datagrams of the pinned source in sequence order; see the module docstring."""

    def __init__(self, takeover_after_s: float, faults: FaultLog) -> None:
        self.takeover_after_s = takeover_after_s
        self.faults = faults
        self.source: Hashable | None = None
        self.epoch = 0  # +1 per owner: a frame's `stream`
        self._last_seq: int | None = None
        self._last_time = -float("inf")

    def admit(self, source: Hashable, seq: int, host_time: float) -> bool:
        """Whether a datagram of `source` (address, session) numbered `seq` is obeyed; counts every refusal."""
        if source != self.source:
            silent = host_time - self._last_time
            if self.source is not None and silent <= self.takeover_after_s:
                self.faults.report("glove.foreign", f"datagram from {source} while {self.source} owns the stream")
                return False
            if self.source is not None:
                self.faults.report("glove.takeover", f"{source} owns the stream after {silent:.2f} s of silence")
            self.source, self._last_seq, self.epoch = source, None, self.epoch + 1
        if self._last_seq is not None and not is_newer(seq, self._last_seq):
            kind = "duplicate" if seq == self._last_seq else "out_of_order"
            self.faults.report(f"glove.{kind}", f"sequence {seq} after {self._last_seq}")
            return False
        self._last_seq, self._last_time = seq, host_time
        return True
