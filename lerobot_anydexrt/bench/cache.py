"""Per-task results on disk as JSON, so an interrupted benchmark resumes where it stopped.

One file per (hand, method, variant, seed) under a folder named by the run size's fingerprint: a result
is reused only by a run of the same size, and deleting a file re-runs exactly that task. Files are
written to a temporary name and renamed, so a run killed mid-write leaves no half file behind.
The folder name also carries `provenance.code_fingerprint()`, a hash of the package source that computes results,
so after a change to a method, a metric or the data protocol a run starts afresh instead of reusing
stale numbers (old folders can be deleted; `anydexrt bench` prints the one it uses).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True, order=True)
class TaskKey:
    """What one task computes: `variant` is "default", an ablation name, a rotation or "real"."""

    hand: str
    method: str
    variant: str
    seed: int

    def filename(self) -> str:
        return f"{self.hand}/{self.method}--{self.variant}--seed{self.seed}.json"


class ResultCache:
    """JSON results of tasks under `root`."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    def path(self, key: TaskKey) -> Path:
        return self.root / key.filename()

    def get(self, key: TaskKey) -> dict[str, Any] | None:
        """The stored result, or None when the task has not run (or its file is unreadable)."""
        try:
            return json.loads(self.path(key).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None

    def put(self, key: TaskKey, result: dict[str, Any]) -> None:
        path = self.path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(result), encoding="utf-8")
        os.replace(tmp, path)
