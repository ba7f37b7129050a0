"""`record_demo`: a real headless `lerobot-record` session on embedded defaults, read back and summarised.

What `make demo` runs and what the recording test drives: LeRobot's own console script as a
subprocess (so plugin discovery, the record loop and the dataset writer are the stock ones), with the
sim glove, sim tracker, mock arm, mock Wuji hand and the robot's sim camera (so image policies can
train on the result), then the dataset loaded with `LeRobotDataset`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features

DEMO_REPO_ID = "local/anydexrt_demo"
DEMO_TASK = "grasp cube"


def lerobot_script(name: str) -> str:
    """Path of a LeRobot console script: beside this interpreter (a venv), else on PATH."""
    beside = Path(sys.executable).parent / name
    found = str(beside) if beside.is_file() else shutil.which(name)
    if found is None:
        raise AnyDexRTError(
            f"`{name}` was not found; install LeRobot's scripts with pip install 'lerobot[core-scripts]'."
        )
    return found


# The devices of the demo: the right hand. `record_command(devices=...)` takes others, e.g. the left hand
# (`--teleop.side=left --robot.side=left`) or the two-handed types.
RIGHT_HAND_DEVICES: tuple[str, ...] = (
    "--robot.type=anydexrt_flexiv_wuji",
    "--robot.sim_camera=true",
    "--teleop.type=anydexrt_manus",
)


def record_command(
    root: Path,
    episodes: int,
    episode_s: float,
    fps: int,
    repo_id: str = DEMO_REPO_ID,
    reset_s: float = 0.5,
    devices: tuple[str, ...] = RIGHT_HAND_DEVICES,
) -> list[str]:
    """The `lerobot-record` command line of the demo (no Hub push, no display, no video encoding)."""
    return [
        lerobot_script("lerobot-record"),
        *devices,
        "--robot.id=demo_robot",
        "--teleop.id=demo_glove",
        "--teleop.default_retargeter=true",  # no calibration of this id: the simulated operator's
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        f"--dataset.num_episodes={episodes}",
        f"--dataset.episode_time_s={episode_s}",
        f"--dataset.reset_time_s={reset_s}",
        f"--dataset.fps={fps}",
        f"--dataset.single_task={DEMO_TASK}",
        "--dataset.push_to_hub=false",
        "--dataset.video=false",
        "--display_data=false",
        "--play_sounds=false",
    ]


def run_script(args: list[str], timeout_s: float = 900.0) -> subprocess.CompletedProcess[str]:
    """Run a LeRobot script headless (stdin closed, so the timers drive it); a failure names its last output."""
    try:
        out = subprocess.run(
            args, capture_output=True, text=True, timeout=timeout_s, stdin=subprocess.DEVNULL, env=os.environ.copy()
        )
    except subprocess.TimeoutExpired:
        raise AnyDexRTError(f"{Path(args[0]).name} did not finish within {timeout_s:.0f} s.") from None
    if out.returncode != 0:
        tail = (out.stderr or out.stdout).strip().splitlines()[-5:]
        raise AnyDexRTError(f"{Path(args[0]).name} failed (exit {out.returncode}): {' | '.join(tail)}")
    return out


def record_demo(
    root: Path,
    episodes: int = 2,
    episode_s: float = 3.0,
    fps: int = 30,
    devices: tuple[str, ...] = RIGHT_HAND_DEVICES,
) -> dict[str, Any]:
    """Record `episodes` episodes of `episode_s` seconds into `root` (must not exist) and summarise them.

    Returns `root`, `repo_id`, `episodes`, `frames`, `fps`, `features` (name -> shape), and the
    retargeting figures read from the data: `retargeted_hz` (new glove frames turned into commands per
    second: frames whose recorded glove echo changed) and `hand_moving_fraction` (frames whose hand
    command differs from the previous one, i.e. the safety pipeline let retargeting drive the hand).
    """
    root = Path(root)
    if root.exists():
        raise AnyDexRTError(f"{root} already exists; lerobot-record writes a new dataset folder, so pick another path.")
    run_script(record_command(root, episodes, episode_s, fps, devices=devices))
    return summarize(root, DEMO_REPO_ID)


def numeric_columns(ds: Any) -> dict[str, np.ndarray]:
    """`observation.state`, `action` and `episode_index` of a LeRobotDataset as numpy arrays (images not decoded)."""
    columns = ds.hf_dataset.select_columns(["observation.state", "action", "episode_index"]).with_format("numpy")[:]
    return {name: np.asarray(values) for name, values in columns.items()}


def summarize(root: Path, repo_id: str) -> dict[str, Any]:
    """Episodes, frames, feature shapes and retargeting figures of a dataset recorded with `anydexrt_manus`."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.datasets.local import video_backend

    ds = LeRobotDataset(repo_id, root=root, video_backend=video_backend())
    table = numeric_columns(ds)
    action_names = ds.meta.features["action"]["names"]
    # One hand's keys, or both with their `left_` / `right_` prefixes.
    unprefixed = [k.removeprefix("left_").removeprefix("right_") for k in action_names]
    glove = table["action"][:, [i for i, k in enumerate(unprefixed) if k in features.glove_keys()]]
    hand = table["action"][:, [i for i, k in enumerate(unprefixed) if k.startswith("hand.")]]
    episode = table["episode_index"]
    same_episode = episode[1:] == episode[:-1]
    new_glove = (np.abs(np.diff(glove, axis=0)).max(axis=1) > 0) & same_episode
    hand_moves = (np.abs(np.diff(hand, axis=0)).max(axis=1) > 1e-6) & same_episode
    seconds = max(int(same_episode.sum()), 1) / ds.fps
    return {
        "root": str(root),
        "repo_id": repo_id,
        "episodes": ds.num_episodes,
        "frames": ds.num_frames,
        "fps": ds.fps,
        "features": {name: tuple(ft["shape"]) for name, ft in ds.meta.features.items()},
        "retargeted_hz": float(new_glove.sum() / seconds),
        "hand_moving_fraction": float(hand_moves.sum() / max(int(same_episode.sum()), 1)),
    }
