"""Who answers the calibration's prompts: an operator at a terminal, or the simulated operator.

The flow is a list of `Step`s (explore a finger, hold an anchor pose, pinch, open the hand). Before each
capture it asks its `Prompter`, which answers `CAPTURE` (go), `REDO` (go back and capture the previous
step again) or `ABORT` (stop; nothing is written and any existing calibration stays as it was). Captures
the glove data refuse are reported back through `rejected`, and the same step is asked again.

- `TerminalPrompter`: prints the instruction and the path of the target-pose picture; Enter captures,
  `r` redoes the previous pose, `q` aborts.
- `SimPrompter` (in `calibration.sim`): makes the simulated operator perform each step, headless.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import Enum
from pathlib import Path
from typing import Protocol, TextIO

import numpy as np

from lerobot_anydexrt.calibration.store import CalibrationError

CONTACT_KINDS: tuple[str, ...] = ("pinch", "near", "open")


class Answer(Enum):
    CAPTURE = "capture"
    REDO = "redo"
    ABORT = "abort"


class CalibrationAborted(CalibrationError):
    """The operator aborted; the previous calibration, if any, is untouched."""


@dataclass(frozen=True)
class Step:
    """One thing the operator is asked to do.

    kind: `explore` (sweep `finger` through its range), `anchor` (hold anchor `index` of `anchor_kind`
    `lateral` / `bending` for `finger`), `pinch` (thumb pad on `finger`'s pad), `near` (thumb close to a
    finger without touching) or `open` (open hand, fingers apart). `target` is the pose to imitate as human
    joint angles (5, 4) when the step has one (the simulated operator performs it), `image` the rendered
    picture of that pose.
    """

    kind: str
    finger: str | None
    instruction: str
    anchor_kind: str | None = None
    index: int = 0
    t: float = 0.0  # an anchor's place along its trajectory (`human.anchors`)
    repeat: int = 0
    target: np.ndarray | None = field(default=None, repr=False, compare=False)
    image: Path | None = None

    @property
    def label(self) -> str:
        parts = [self.kind, self.finger or "hand", self.anchor_kind or ""]
        suffix = (
            f"{self.index + 1}"
            if self.kind == "anchor"
            else f"#{self.repeat + 1}"
            if self.kind in CONTACT_KINDS
            else ""
        )
        return " ".join(p for p in parts if p) + (f" {suffix}" if suffix else "")


class Prompter(Protocol):
    """Answers the flow's prompts; see the module docstring."""

    def ask(self, step: Step, position: int, total: int) -> Answer: ...

    def rejected(self, step: Step, reason: str) -> None: ...

    def info(self, message: str) -> None: ...


class TerminalPrompter:
    """Interactive prompts on a terminal: Enter captures, `r` redoes the previous pose, `q` aborts."""

    def __init__(self, read: Callable[[str], str] = input, out: TextIO = sys.stdout) -> None:
        self._read = read
        self._out = out

    def ask(self, step: Step, position: int, total: int) -> Answer:
        self.info(f"\n[{position + 1}/{total}] {step.instruction}")
        if step.image is not None:
            self.info(f"    target pose: {step.image}")
        while True:
            try:
                reply = self._read("    Enter = capture, r = redo previous, q = abort > ").strip().lower()
            except EOFError:
                return Answer.ABORT
            if reply in ("", "c"):
                return Answer.CAPTURE
            if reply == "r":
                return Answer.REDO
            if reply == "q":
                return Answer.ABORT
            self.info("    please press Enter, r or q")

    def rejected(self, step: Step, reason: str) -> None:
        self.info(f"    capture refused: {reason}")

    def info(self, message: str) -> None:
        print(message, file=self._out, flush=True)
