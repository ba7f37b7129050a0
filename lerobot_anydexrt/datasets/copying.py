"""Reading a dataset recorded with this plugin, and writing a copy of it with some features rewritten.

LeRobot's own writer (`LeRobotDataset.create`, `add_frame`, `save_episode`) writes the copy, so its
per-episode and dataset statistics, episode index and images are computed exactly as `lerobot-record`
computes them; only the rewritten features are ours. (`dataset_tools.modify_features` copies the
source's statistics, so a feature it re-adds has none, and LeRobot's normaliser then passes it through
unnormalised.)
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from lerobot_anydexrt.datasets.local import open_local, read_info, video_backend
from lerobot_anydexrt.datasets.validation import check_values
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
    repaired: int = 0  # glove rows held at the last good sample (`validation.check_values`)

    def names(self, feature: str) -> list[str]:
        return list(self.dataset.meta.features[feature]["names"])

    def episode_rows(self, episode: int) -> np.ndarray:
        return np.flatnonzero(self.columns["episode_index"] == episode)


def _names(info: dict[str, Any], feature: str, root: Path) -> list[str]:
    names = info.get("features", {}).get(feature, {}).get("names")
    if not isinstance(names, list) or not names:
        raise AnyDexRTError(
            f"Dataset {root} has no named `{feature}` feature; it was not recorded with the anydexrt_manus "
            "teleoperator."
        )
    return names


def require_new_output(out: str | Path) -> Path:
    """`out` as a path, after checking nothing is there: a copy never writes into an existing dataset."""
    path = Path(out).expanduser()
    if path.exists():
        raise AnyDexRTError(f"The output dataset {path} already exists; choose a new --out folder.")
    return path


def read_recording(root: str | Path, prefix: str = "", repair_glove: bool = False) -> Recording:
    """The dataset at `root`, after checking its actions are this plugin's (the robot command, then the raw
    operator data, `features.operator_keys`, with the glove stream) and its values (`validation.check_values`);
    `prefix`: the side's keys (`left_`, `right_`) of a two-handed recording."""
    root = Path(root).expanduser()
    info = read_info(root)  # what it holds first; whether it is complete when it is opened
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
    dataset = open_local(root)
    table = dataset.hf_dataset.with_format("numpy")
    columns = {k: np.asarray(table[k]) for k in _COLUMNS}
    columns, repaired = check_values(root, columns, action, repair_glove, prefix)
    episodes = sorted(int(e) for e in np.unique(columns["episode_index"]))
    return Recording(root, dataset, columns, episodes, repaired)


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
    frames = 0
    bar = tqdm(
        total=len(recording.columns["episode_index"]), desc=f"write {out.name}", unit="frame", disable=not progress
    )

    def create(root: Path) -> LeRobotDataset:
        meta = src.meta
        return LeRobotDataset.create(
            repo_id,
            src.fps,
            features,
            root=root,
            robot_type=meta.robot_type,
            use_videos=bool(meta.video_keys),
            video_backend=video_backend(),
        )

    def fill(dst: LeRobotDataset) -> None:
        nonlocal frames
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

    write_atomically(out, create, fill)
    bar.close()
    return frames


def write_atomically(
    out: Path, create: Callable[[Path], LeRobotDataset], fill: Callable[[LeRobotDataset], None]
) -> None:
    """Build a dataset in a hidden folder beside `out` and move it into place only when complete: an
    interrupted build leaves nothing at `out`, and what a killed one leaves never blocks the retry."""
    tmp = partial_path(out)
    shutil.rmtree(tmp, ignore_errors=True)
    dst = None
    try:
        dst = create(tmp)
        fill(dst)
        dst.finalize()
        tmp.rename(out)
    finally:
        if dst is not None:  # close its writers first, or they write into the folder after it is removed
            with contextlib.suppress(Exception):
                dst.finalize()
        shutil.rmtree(tmp, ignore_errors=True)


def partial_path(out: Path) -> Path:
    """Where a copy is written before it is moved to `out`: a hidden folder beside it (same file system)."""
    return out.with_name(f".{out.name}.partial")


def _image(chw: Any) -> np.ndarray:
    """A camera frame as the dataset returns it (C, H, W floats in [0, 1]) back to what `add_frame` takes
    (H, W, C uint8; exact for images stored as PNG)."""
    return np.round(chw.numpy().transpose(1, 2, 0) * 255.0).clip(0, 255).astype(np.uint8)


def dataset_features(recording: Recording) -> dict[str, Any]:
    """The source's features without LeRobot's bookkeeping ones (index, timestamps), which the writer adds."""
    from lerobot.utils.constants import DEFAULT_FEATURES

    return {k: dict(v) for k, v in recording.dataset.meta.features.items() if k not in DEFAULT_FEATURES}
