"""The copy of a recording a policy is trained on: `observation.state` with the robot's slots only.

A recording keeps the operator's raw data (glove fingertips, tracker pose, palm length) as echo slots of
`observation.state`, because that is the only place a float survives `lerobot-record`
(`robots/anydexrt_flexiv_wuji/features.py`). A policy must not read them: deployed without a glove it
would see the echo of its own actions there. The copy moves them to `observation.operator`, which ACT
and diffusion do not read (their robot state is the feature named `observation.state`), keeps every
other feature, episode, task and timestamp, and has its statistics computed by LeRobot's writer, so
the policy's normaliser sees the statistics of the slots it is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from lerobot_anydexrt.datasets.copying import STATE, dataset_features, read_recording, write_copy
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features as keys

OPERATOR = "observation.operator"


@dataclass(frozen=True)
class TrainingCopyResult:
    root: Path
    episodes: int
    frames: int
    robot_slots: int
    operator_slots: int


def training_copy(
    root: str | Path, out: str | Path, repo_id: str | None = None, progress: bool = True, repair_glove: bool = False
) -> TrainingCopyResult:
    """Write the recording at `root` to `out` with the operator echo moved from `observation.state` to
    `observation.operator` (`repair_glove`: hold bad glove samples instead of refusing, `validation`)."""
    rec = read_recording(root, need="echo", repair_glove=repair_glove)
    features = dataset_features(rec)
    names = rec.names(STATE)
    echo = [names.index(k) for k in keys.echo_keys()]
    robot = [i for i in range(len(names)) if i not in set(echo)]
    state = rec.columns[STATE].astype(np.float32)
    features[STATE] = {**features[STATE], "names": [names[i] for i in robot], "shape": (len(robot),)}
    features[OPERATOR] = {**features[STATE], "names": keys.echo_keys(), "shape": (len(echo),)}

    def rewrite(i: int) -> dict[str, np.ndarray]:
        return {STATE: state[i, robot], OPERATOR: state[i, echo]}

    frames = write_copy(rec, out, repo_id or f"{rec.dataset.repo_id}_train", features, rewrite, progress)
    return TrainingCopyResult(Path(out).expanduser(), len(rec.episodes), frames, len(robot), len(echo))
