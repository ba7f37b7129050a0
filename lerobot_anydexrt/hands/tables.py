"""Robot fingertip sample tables: joints, tip positions and tip frames, cached on disk.

Building a table runs forward kinematics on ~100k joint samples (seconds); the cache makes every later
use a file read. The cache key hashes the URDF content, the spec, the sampler, n, seed and the table
format, so editing any of them builds a new table; a damaged cache file is rebuilt, never trusted.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import re
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from safetensors import safe_open
from safetensors.numpy import save_file
from tqdm import tqdm

from lerobot_anydexrt import settings
from lerobot_anydexrt.frames import FRAME_RULE_VERSION
from lerobot_anydexrt.hands.model import HandModel
from lerobot_anydexrt.hands.samplers import get_sampler, sample_joints

log = logging.getLogger(__name__)

# Bump when samplers or the table layout change, so old cache files are not reused.
TABLE_FORMAT = 2
BUILD_CHUNK = 10_000


@dataclass(frozen=True)
class SampleTable:
    """N robot samples: q (N, D), tips (N, F, 3), frames (N, F, 3, 3), all float32."""

    q: np.ndarray
    tips: np.ndarray
    frames: np.ndarray

    def __len__(self) -> int:
        return len(self.q)


def table_key(hand: HandModel, sampler: str, n: int, seed: int, headroom: float = 0.0) -> str:
    """Hash of everything a table depends on (a table without headroom keeps the key it always had)."""
    parts = {
        "format": TABLE_FORMAT,
        "frame_rule": FRAME_RULE_VERSION,
        "urdf": hand.urdf_hash,
        "spec": hand.spec.fingerprint(),
        "sampler": sampler,
        "n": n,
        "seed": seed,
    } | ({"headroom": headroom} if headroom else {})
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def table_path(hand: HandModel, sampler: str, n: int, seed: int, headroom: float = 0.0) -> Path:
    safe_name = re.sub(r"[^\w.-]", "_", hand.name)
    key = table_key(hand, sampler, n, seed, headroom)[:16]
    room = f"-h{headroom:g}" if headroom else ""
    return settings.cache_dir() / "hand_tables" / f"{safe_name}-{sampler}{room}-n{n}-s{seed}-{key}.safetensors"


@contextmanager
def _torch_threads(threads: int) -> Iterator[None]:
    """Run with `threads` intra-op torch threads, restoring the setting after."""
    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def build_table(
    hand: HandModel,
    sampler: str = "human_like",
    n: int = 100_000,
    seed: int = 0,
    threads: int = 1,
    headroom: float = 0.0,
) -> SampleTable:
    """Draw n joint samples and run forward kinematics on them (no cache), with a progress bar.

    Batched FK is many small tensor ops, so by default it runs on one torch thread: more threads cost
    more in synchronisation than they save (see docs/bench-hands.md).
    """
    q = sample_joints(hand, sampler, n, seed, headroom).astype(np.float32)
    tips = np.empty((n, len(hand.fingers), 3), np.float32)
    frames = np.empty((n, len(hand.fingers), 3, 3), np.float32)
    with (
        _torch_threads(threads),
        tqdm(total=n, desc=f"{hand.name} {sampler} table", unit="sample", disable=None) as bar,
    ):
        for start in range(0, n, BUILD_CHUNK):
            stop = min(start + BUILD_CHUNK, n)
            tips[start:stop], frames[start:stop] = hand.forward(q[start:stop])
            bar.update(stop - start)
    return SampleTable(q, tips, frames)


def sample_table(
    hand: HandModel,
    sampler: str = "human_like",
    n: int = 100_000,
    seed: int = 0,
    cache: bool = True,
    headroom: float = 0.0,
) -> SampleTable:
    """The fingertip sample table of `hand` (`headroom`: `samplers.sample_joints`), from the cache when built before."""
    get_sampler(sampler)  # unknown names fail before any work
    if not cache:
        return build_table(hand, sampler, n, seed, headroom=headroom)
    path = table_path(hand, sampler, n, seed, headroom)
    key = table_key(hand, sampler, n, seed, headroom)
    table = _read(path, key)
    if table is None:
        table = build_table(hand, sampler, n, seed, headroom=headroom)
        _write(path, table, key)
    return table


def _checksum(table: SampleTable) -> str:
    digest = hashlib.sha256()
    for array in (table.q, table.tips, table.frames):
        digest.update(np.ascontiguousarray(array).data)
    return digest.hexdigest()


def _read(path: Path, key: str) -> SampleTable | None:
    """The cached table at `path`, or None when it is missing, for another key, or damaged."""
    if not path.exists():
        return None
    try:
        with safe_open(path, framework="numpy") as file:
            metadata = file.metadata() or {}
            table = SampleTable(file.get_tensor("q"), file.get_tensor("tips"), file.get_tensor("frames"))
        intact = metadata.get("key") == key and metadata.get("sha256") == _checksum(table)
    except Exception as exc:  # noqa: BLE001 - whatever is wrong with the file, it is rebuilt
        log.warning("rebuilding unreadable sample table %s (%s)", path, exc)
        return None
    if not intact:
        log.warning("rebuilding sample table %s: its checksum or key does not match", path)
        return None
    return table


def _write(path: Path, table: SampleTable, key: str) -> None:
    """Write atomically (temp file + rename) so a reader never sees half a table."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    os.close(fd)
    try:
        metadata = {"key": key, "sha256": _checksum(table)}
        save_file({"q": table.q, "tips": table.tips, "frames": table.frames}, tmp, metadata=metadata)
        os.replace(tmp, path)
    except OSError as exc:
        log.warning("could not cache sample table at %s (%s); it will be rebuilt next time", path, exc)
        Path(tmp).unlink(missing_ok=True)
