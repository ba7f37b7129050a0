"""A glove source worn on a configured hand: frames of the other hand are refused, a left hand's are
mirrored into the shared right-hand convention (`lerobot_anydexrt.sides`) before anything reads them."""

from __future__ import annotations

import dataclasses

from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.sides import mirror_points

from .base import GloveSource
from .frame import GloveFrame


class SidedGlove(GloveSource):
    """`source` read as the `side` hand's glove."""

    def __init__(self, source: GloveSource, side: str, faults: FaultLog) -> None:
        super().__init__(source.clock)
        self.source, self.side, self.faults = source, side, faults
        self._seen: tuple[GloveFrame, GloveFrame | None] | None = None  # (source frame, what it gave)

    def start(self) -> None:
        self.source.start()

    def stop(self) -> None:
        self.source.stop()

    def latest(self) -> GloveFrame | None:
        frame = self.source.latest()
        if frame is None:
            return None
        if self._seen is not None and self._seen[0] is frame:
            return self._seen[1]
        out: GloveFrame | None = frame
        if frame.side is not None and frame.side != self.side:
            self.faults.report(
                "glove.side",
                f"the glove streams the {frame.side} hand but this teleoperator serves the {self.side} hand; set "
                f"--teleop.side={frame.side} or send the {self.side} glove",
            )
            out = None
        elif self.side == "left":
            out = dataclasses.replace(frame, points=mirror_points(frame.points), side=None)
        self._seen = (frame, out)
        return out

    def age(self) -> float:
        return self.source.age()
