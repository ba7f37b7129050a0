"""Reading a dataset recorded with this plugin, and writing a copy of it with some features rewritten.

LeRobot's own writer (`LeRobotDataset.create`, `add_frame`, `save_episode`) writes the copy, so its
per-episode and dataset statistics, episode index and images are computed exactly as `lerobot-record`
computes them; only the rewritten features are ours. (`dataset_tools.modify_features` copies the
source's statistics, so a feature it re-adds has none, and LeRobot's normaliser then passes it through
unnormalised.)
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features as keys

if TYPE_CHECKING:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

ACTION, STATE = "action", "observation.state"
# Numeric columns every recording has, read once for the rewrites.
_COLUMNS = (ACTION, STATE, "episode_index", "task_index")


@dataclass(frozen=True)
class Recording:
    """A recorded dataset read once: the dataset, its numeric columns (rows in dataset order) and its episodes."""

    root: Path
    dataset: LeRobotDataset
    columns: dict[str, np.ndarray]
    episodes: list[int]

    def names(self, feature: str) -> list[str]:
        return list(self.dataset.meta.features[feature]["names"])

    def episode_rows(self, episode: int) -> np.ndarray:
        return np.flatnonzero(self.columns["episode_index"] == episode)


def _names(info: dict[str, Any], feature: str, root: Path) -> list[str]:
    names = info.get("features", {}).get(feature, {}).get("names")
    if not isinstance(names, list) or not names:
        raise AnyDexRTError(
            f"Dataset {root} has no named `{feature}` feature; it was not recorded with the anydexrt_manus teleoperator."
        )
    return names


def require_new_output(out: str | Path) -> Path:
    """`out` as a path, after checking nothing is there: a copy never writes into an existing dataset."""
    path = Path(out).expanduser()
    if path.exists():
        raise AnyDexRTError(f"The output dataset {path} already exists; choose a new --out folder.")
    return path


def read_recording(root: str | Path, prefix: str = "") -> Recording:
    """The dataset at `root`, after checking its actions are this plugin's: the robot command, then the raw
    operator data (`features.operator_keys`, with the glove stream); `prefix`: the side's keys (`left_`,
    `right_`) of a two-handed recording."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root).expanduser()
    path = root / "meta" / "info.json"
    if not path.is_file():
        raise AnyDexRTError(f"{root} is not a LeRobotDataset (no meta/info.json); pass the dataset's root folder.")
    info = json.loads(path.read_text())
    action = _names(info, ACTION, root)
    missing = [prefix + k for k in keys.glove_keys() if prefix + k not in action]
    if missing:
        raise AnyDexRTError(
            f"Dataset {root} has no raw glove stream ({missing[0]} is not in {ACTION}); only datasets recorded with "
            "--teleop.type=anydexrt_manus (or anydexrt_bi_manus, with --side) hold it."
        )
    side = [k.removeprefix(prefix) for k in action if k.startswith(prefix)]
    if [k for k in side if not k.startswith("hand.")] != keys.arm_action_keys() + keys.operator_keys():
        raise AnyDexRTError(
            f"The actions of {root} are not arm TCP + hand joints + operator data of the anydexrt_flexiv_wuji robot; "
            "this tool handles only those."
        )
    dataset = LeRobotDataset(info.get("repo_id") or "local/source", root=root)
    table = dataset.hf_dataset.with_format("numpy")
    columns = {k: np.asarray(table[k]) for k in _COLUMNS}
    episodes = sorted(int(e) for e in np.unique(columns["episode_index"]))
    return Recording(root, dataset, columns, episodes)


def write_copy(
    recording: Recording,
    out: str | Path,
    repo_id: str,
    features: dict[str, Any],
    rewrite: Callable[[int], dict[str, np.ndarray]],
    progress: bool = True,
) -> int:
    """Write a new dataset at `out` with `features` (the source's, some renamed or added) and return its frame
    count. `rewrite(i)` gives the rewritten features of source row i; every other feature is copied."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    out = require_new_output(out)
    src = recording.dataset
    sample = rewrite(0)
    copied = [k for k in features if k not in sample]
    cameras = [k for k in copied if k in src.meta.camera_keys]
    table = src.hf_dataset.with_format("numpy")
    numeric = {k: np.asarray(table[k]) for k in copied if k not in cameras}
    tasks = {int(i): str(t) for t, i in zip(src.meta.tasks.index, src.meta.tasks["task_index"])}
    dst = LeRobotDataset.create(
        repo_id, src.fps, features, root=out, robot_type=src.meta.robot_type, use_videos=bool(src.meta.video_keys)
    )
    frames = 0
    bar = tqdm(
        total=len(recording.columns["episode_index"]), desc=f"write {out.name}", unit="frame", disable=not progress
    )
    for episode in recording.episodes:
        for i in recording.episode_rows(episode):
            item = src[int(i)] if cameras else {}
            frame = {k: _image(item[k]) if k in cameras else numeric[k][i] for k in copied}
            frame |= rewrite(int(i))
            frame["task"] = tasks[int(recording.columns["task_index"][i])]
            dst.add_frame(frame)
            frames += 1
            bar.update()
        dst.save_episode()
    bar.close()
    dst.finalize()
    return frames


def _image(chw: Any) -> np.ndarray:
    """A camera frame as the dataset returns it (C, H, W floats in [0, 1]) back to what `add_frame` takes
    (H, W, C uint8; exact for images stored as PNG)."""
    return np.round(chw.numpy().transpose(1, 2, 0) * 255.0).clip(0, 255).astype(np.uint8)


def dataset_features(recording: Recording) -> dict[str, Any]:
    """The source's features without LeRobot's bookkeeping ones (index, timestamps), which the writer adds."""
    from lerobot.utils.constants import DEFAULT_FEATURES

    return {k: dict(v) for k, v in recording.dataset.meta.features.items() if k not in DEFAULT_FEATURES}
