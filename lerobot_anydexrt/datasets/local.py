"""Open a LeRobotDataset from a local folder only, with one sentence for every way the folder can be broken.

`LeRobotDataset(repo_id, root=...)` falls back to downloading from the Hugging Face Hub whenever a
metadata or data file is missing or unreadable (after a killed recording: `meta/episodes` is missing and
the data parquet has no footer), which offline ends in an `httpx.ConnectError` and online may fetch
someone else's dataset of that name. The plugin's tools therefore check the folder first and never let the
loader reach for the Hub: an incomplete recording names `anydexrt recover`, a damaged file names itself.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from lerobot_anydexrt.errors import AnyDexRTError

if TYPE_CHECKING:
    from lerobot.datasets.lerobot_dataset import LeRobotDataset


class DatasetError(AnyDexRTError):
    """A local dataset folder is missing, incomplete or damaged."""


def read_info(root: Path) -> dict[str, Any]:
    """`meta/info.json` of the dataset at `root`, checked to be a JSON object with features and fps."""
    path = root / "meta" / "info.json"
    if not path.is_file():
        raise DatasetError(f"{root} is not a LeRobotDataset (no meta/info.json); pass the dataset's root folder.")
    try:
        info = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DatasetError(f"{path} is not valid JSON ({exc}); the dataset's metadata is damaged.") from None
    if not isinstance(info, dict) or not isinstance(info.get("features"), dict) or "fps" not in info:
        raise DatasetError(f"{path} lacks the features or fps of a LeRobotDataset; the metadata is damaged.")
    return info


def unreadable_parquet(root: Path, folder: str) -> list[Path]:
    """The parquet files under `root/folder` that no reader opens (no footer: a writer was killed)."""
    import pyarrow.parquet as pq

    bad = []
    for path in sorted((root / folder).rglob("*.parquet")):
        try:
            pq.read_metadata(path)
        except (OSError, ValueError):
            bad.append(path)
    return bad


def check_complete(root: Path) -> dict[str, Any]:
    """The info of a complete local dataset at `root`; an incomplete or damaged one is a `DatasetError`."""
    info = read_info(root)
    episodes = list((root / "meta" / "episodes").rglob("*.parquet"))
    broken = unreadable_parquet(root, "data") + unreadable_parquet(root, "meta")
    if not episodes or not list((root / "data").rglob("*.parquet")) or broken:
        what = f"{broken[0].relative_to(root)} has no footer" if broken else "meta/episodes is missing"
        raise DatasetError(
            f"The dataset {root} is incomplete ({what}): its recording was killed before it finished; "
            f"run `anydexrt recover --dataset {root}` to restore its finished episodes."
        )
    return info


def video_backend() -> str:
    """LeRobot's video decoder for this machine, chosen quietly: torchcodec where its FFmpeg libraries load, else
    pyav (left to choose, LeRobot logs torchcodec's whole loading traceback where they are missing)."""
    try:
        import torchcodec  # noqa: F401
    except (ImportError, OSError, RuntimeError):
        return "pyav"
    return "torchcodec"


def open_local(root: str | Path, **kwargs: Any) -> LeRobotDataset:
    """`LeRobotDataset` of the complete local dataset at `root` (never downloaded; `kwargs`: e.g. episodes)."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    root = Path(root).expanduser()
    info = check_complete(root)
    try:
        return LeRobotDataset(
            info.get("repo_id") or "local/dataset", root=root, video_backend=video_backend(), **kwargs
        )
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise DatasetError(f"The dataset {root} cannot be read ({type(exc).__name__}: {exc}); it is damaged.") from None
