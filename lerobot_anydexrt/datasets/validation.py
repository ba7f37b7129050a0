"""Values a dataset tool refuses to copy: non-finite robot data, and glove samples that are not a hand.

A recording can hold bad values (a glove glitch echoed before this plugin checked it, a file edited by
hand). Copied on, they poison the new dataset's statistics and every policy normalised with them. The
robot's own slots (actions, measured state) are never guessed: a non-finite one refuses the copy. The raw
glove fingertips can be repaired the way the teleoperator handles a bad frame live: hold the last good
sample of the episode (`--repair-glove`); without the flag they refuse the copy, naming where they are.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.datasets.local import DatasetError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features as keys
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.frame import MAX_REACH_M

# The same bound the glove sources apply to every frame (`glove.frame.frame_fault`), metres.
MAX_GLOVE_M = MAX_REACH_M + 0.1


def bad_glove_rows(glove: np.ndarray) -> np.ndarray:
    """Rows (N,) of glove fingertip values (N, 15) that are non-finite or beyond a hand's reach."""
    with np.errstate(invalid="ignore"):
        return ~np.all(np.isfinite(glove) & (np.abs(glove) <= MAX_GLOVE_M), axis=1)


def check_values(
    root: object, columns: dict[str, np.ndarray], action_names: list[str], repair_glove: bool, prefix: str = ""
) -> tuple[dict[str, np.ndarray], int]:
    """`columns` with bad glove rows held at the episode's previous good row (when `repair_glove`), and how
    many rows that repaired; any other non-finite value, or bad glove rows without the flag, is refused."""
    action = np.array(columns["action"], dtype=np.float64)
    state = np.asarray(columns["observation.state"], dtype=np.float64)
    glove = [action_names.index(prefix + k) for k in keys.glove_keys()]
    others = sorted(set(range(action.shape[1])) - set(glove))
    for name, values in (("action", action[:, others]), ("observation.state", state)):
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.flatnonzero(bad.any(axis=1))[0])
            raise DatasetError(
                f"{root} holds {int(bad.sum())} non-finite {name} values (first at frame {row}, episode "
                f"{int(columns['episode_index'][row])}); robot data is never guessed, re-record or drop that episode."
            )
    bad = bad_glove_rows(action[:, glove])
    if not bad.any():
        return columns, 0
    first = int(np.flatnonzero(bad)[0])
    where = f"{int(bad.sum())} frames of glove fingertips are non-finite or beyond {MAX_GLOVE_M:.2f} m"
    if not repair_glove:
        raise DatasetError(
            f"In {root}, {where} (first: frame {first}, episode {int(columns['episode_index'][first])}); "
            "pass --repair-glove to hold the last good sample of the episode instead."
        )
    episode = columns["episode_index"]
    for e in np.unique(episode):
        rows = np.flatnonzero(episode == e)
        good = rows[~bad[rows]]
        if good.size == 0:
            raise DatasetError(f"In {root}, episode {int(e)} has no valid glove sample; drop that episode.")
        for i in rows[bad[rows]]:  # the previous good row, else the first good one of the episode
            before = good[good < i]
            action[i, glove] = action[before[-1] if before.size else good[0], glove]
    return {**columns, "action": action.astype(np.float32)}, int(bad.sum())
