"""Replay glove: a recorded human-data file, or the raw glove stream of a recorded dataset episode.

Frames play at a fixed rate on the source's clock (inject one to step a test deterministically). A
dataset recorded by this plugin carries the fingertips as `glove.*` slots of `action`, each row the input
of that row's command.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.human.data import load_human
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.features import glove_keys
from lerobot_anydexrt.sides import to_shared_convention

from .base import Clock
from .ticked import TickedGlove

ACTION = "action"


class ReplayGlove(TickedGlove):
    """Plays `points (N, 21 | 5, 3)` at `rate` Hz; with `loop` it starts over, else it goes stale at the end."""

    def __init__(self, points: np.ndarray, rate: float, loop: bool = True, clock: Clock = time.monotonic) -> None:
        super().__init__(rate, clock)
        points = np.asarray(points, dtype=np.float64)
        if points.ndim != 3 or points.shape[1:] not in ((21, 3), (5, 3)) or len(points) == 0:
            raise HumanDataError(f"Replay needs (N, 21, 3) keypoints or (N, 5, 3) fingertips, got {points.shape}.")
        self.points = points
        self.loop = loop

    @property
    def last_tick(self) -> int | None:
        return None if self.loop else len(self.points) - 1

    def points_at(self, tick: int) -> np.ndarray:
        return self.points[tick % len(self.points)]


def open_replay(path: Path, episode: int, rate: float, loop: bool, clock: Clock = time.monotonic) -> ReplayGlove:
    """A replay source for a human-data file (at its timestamps' rate, else `rate`; a left glove's data mirrored
    into the shared convention) or a dataset root (at its fps; recorded in that convention)."""
    path = Path(path).expanduser()
    if (path / "meta" / "info.json").is_file():
        points, fps = dataset_glove_stream(path, episode)
        return ReplayGlove(points, fps, loop, clock)

    data = to_shared_convention(load_human(path))
    if data.timestamps is not None and len(data) > 1 and np.median(np.diff(data.timestamps)) > 0:
        rate = 1.0 / float(np.median(np.diff(data.timestamps)))
    return ReplayGlove(data.keypoints if data.keypoints is not None else data.fingertips, rate, loop, clock)


def dataset_glove_stream(root: str | Path, episode: int) -> tuple[np.ndarray, float]:
    """The recorded fingertips (N, 5, 3) of one episode of a dataset root, and its fps."""
    from lerobot_anydexrt.datasets.local import open_local, read_info

    root = Path(root)
    info = read_info(root)
    names = info.get("features", {}).get(ACTION, {}).get("names") or []
    missing = [k for k in glove_keys() if k not in names]
    if missing:
        raise HumanDataError(
            f"Dataset {root} has no raw glove stream ({missing[0]} is not in {ACTION}); "
            "record it with --teleop.type=anydexrt_manus."
        )
    ds = open_local(root, episodes=[episode])
    table = ds.hf_dataset.select_columns([ACTION, "episode_index"]).with_format("numpy")[:]  # images not decoded
    rows = np.asarray(table[ACTION])[np.asarray(table["episode_index"]) == episode]
    if len(rows) == 0:
        raise HumanDataError(f"Episode {episode} of {root} has no frames to replay.")
    idx = [names.index(k) for k in glove_keys()]
    return np.asarray(rows[:, idx], dtype=np.float64).reshape(-1, 5, 3), float(info["fps"])
