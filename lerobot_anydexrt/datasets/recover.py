"""`anydexrt recover`: restore every finished episode of a recording whose `lerobot-record` was killed.

What LeRobot 0.6.1's writer leaves after a SIGKILL or power loss during episode k (SIGINT is safe: the
record loop finalizes the dataset): the data parquet holds episodes 0..k-1 as complete row groups but no
footer (its `ParquetWriter` is closed only by `finalize`), `meta/episodes` is missing (episode metadata is
buffered, 10 episodes per write), `meta/info.json`, `meta/stats.json` and `meta/tasks.parquet` describe
episodes 0..k-1, and `images/` holds the PNGs of the episode in progress. Nothing of this is readable by
`LeRobotDataset`, which then tries the Hub.

Recovery, offline: the data files get their footer back (`parquet_footer`), the finished episodes are read
from them and written as a new dataset by LeRobot's own writer (so `meta/episodes`, statistics and info
are LeRobot's), first into a hidden temporary folder that is then moved into place. The damaged folder is
kept beside it as `<root>.damaged` (or the result goes to `--out`). The episode in progress is lost.
"""

from __future__ import annotations

import io
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.datasets.copying import write_atomically
from lerobot_anydexrt.datasets.local import DatasetError, check_complete, read_info, video_backend
from lerobot_anydexrt.datasets.parquet_footer import FooterError, repair


@dataclass(frozen=True)
class RecoverResult:
    root: Path
    episodes: int
    frames: int
    damaged: Path | None  # where the damaged original was kept (None with --out)


def _features(info: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """info.json's features with shapes as tuples, as LeRobot's loader hands them to its schema code."""
    return {k: {**v, "shape": tuple(v["shape"])} for k, v in info["features"].items()}


def _values_per_row(arrow_type: Any) -> list[int]:
    """Leaf values one row holds in each leaf column of `arrow_type` (fixed-size lists multiply)."""
    import pyarrow as pa

    if pa.types.is_fixed_size_list(arrow_type):
        return [arrow_type.list_size * n for n in _values_per_row(arrow_type.value_type)]
    if pa.types.is_struct(arrow_type):
        return [n for child in arrow_type for n in _values_per_row(child.type)]
    if pa.types.is_list(arrow_type) or pa.types.is_large_list(arrow_type):
        raise FooterError("variable-length list columns")
    return [1]


def read_finished_episodes(root: Path, info: dict[str, Any]) -> Any:
    """One arrow table of every complete row group of the data files (footers rebuilt in a scratch copy)."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    from lerobot.datasets.feature_utils import get_hf_features_from_features

    schema = get_hf_features_from_features(_features(info)).arrow_schema
    per_row = [n for f in schema for n in _values_per_row(f.type)]
    tables = []
    with tempfile.TemporaryDirectory(prefix="anydexrt-recover-") as scratch:
        for path in sorted((root / "data").rglob("*.parquet")):
            try:
                tables.append(pq.read_table(path))
                continue
            except (OSError, ValueError):
                pass
            copy = Path(scratch) / path.name
            shutil.copyfile(path, copy)
            try:
                if repair(copy, schema, per_row):
                    tables.append(pq.read_table(copy))
            except (FooterError, OSError, ValueError) as exc:
                raise DatasetError(
                    f"{path} cannot be repaired ({exc}); its finished episodes are lost, the rest is recovered "
                    "only if you move that file away."
                ) from None
    if not tables:
        raise DatasetError(f"{root} holds no finished episode to recover (killed during its first episode).")
    return pa.concat_tables([t.select(schema.names).cast(schema) for t in tables])


def _tasks(root: Path) -> dict[int, str]:
    import pandas as pd

    try:
        tasks = pd.read_parquet(root / "meta" / "tasks.parquet")
    except (OSError, ValueError) as exc:
        raise DatasetError(f"{root}/meta/tasks.parquet cannot be read ({exc}); the task names are lost.") from None
    return {int(i): str(t) for t, i in zip(tasks.index, tasks["task_index"])}


def _image(cell: dict[str, Any]) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(cell["bytes"])).convert("RGB"))


def recover_dataset(root: str | Path, out: str | Path | None = None) -> RecoverResult:
    """Restore the finished episodes of the killed recording at `root` (see the module docstring)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset
    from lerobot.utils.constants import DEFAULT_FEATURES

    root = Path(root).expanduser()
    info = read_info(root)
    try:
        check_complete(root)
    except DatasetError:
        pass
    else:
        raise DatasetError(f"{root} is a complete dataset; there is nothing to recover.")
    features = _features(info)
    videos = [k for k, v in features.items() if v.get("dtype") == "video"]
    if videos:
        raise DatasetError(
            f"{root} stores {videos[0]} as video, which this tool cannot recover; record with --dataset.video=false "
            "to make recordings recoverable."
        )
    target = root if out is None else Path(out).expanduser()
    if out is not None and target.exists():
        raise DatasetError(f"The output dataset {target} already exists; choose a new --out folder.")
    damaged = root.with_name(root.name + ".damaged")
    if out is None and damaged.exists():
        raise DatasetError(f"{damaged} exists from an earlier recovery; move it away first.")
    table = read_finished_episodes(root, info)
    tasks = _tasks(root)
    columns = {k: table.column(k).to_pylist() for k in table.column_names}
    kept = {k: v for k, v in features.items() if k not in DEFAULT_FEATURES}
    images = [k for k, v in kept.items() if v["dtype"] == "image"]
    episodes = np.asarray(columns["episode_index"])
    order = sorted(set(episodes.tolist()))

    def create(tmp: Path) -> LeRobotDataset:
        repo_id = info.get("repo_id") or "local/recovered"
        return LeRobotDataset.create(
            repo_id,
            info["fps"],
            kept,
            root=tmp,
            robot_type=info.get("robot_type"),
            use_videos=False,
            video_backend=video_backend(),
        )

    def fill(dst: LeRobotDataset) -> None:
        for episode in order:
            for i in np.flatnonzero(episodes == episode):
                frame = {
                    k: _image(columns[k][i])
                    if k in images
                    else np.asarray(columns[k][i], dtype=v["dtype"]).reshape(v["shape"])
                    for k, v in kept.items()
                }
                frame["task"] = tasks[int(columns["task_index"][i])]
                dst.add_frame(frame)
            dst.save_episode()
        if out is None:  # the damaged original moves aside just before the recovered dataset takes its place
            dst.finalize()
            root.rename(damaged)

    write_atomically(target, create, fill)
    return RecoverResult(target, len(order), len(episodes), damaged if out is None else None)
