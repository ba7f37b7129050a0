"""Re-retargeting a recorded LeRobotDataset: new hand actions from its saved raw glove stream.

Every episode recorded with this plugin keeps the operator's raw fingertips (`glove.*` slots of `action`,
after the command they produced: `robots/.../features.py`). Replaying that stream
through the `anydexrt_manus` teleoperator's own pipeline (retargeter, then the safety pipeline: engage
gate, smoothing, clamps, velocity limits) gives the hand actions the session would have produced for
another robot hand or a newer calibration. The teleoperator itself does the work, fed by a replay glove
on a clock stepped at the dataset's frame times, so nothing of its pipeline is re-implemented here.

What is kept and what is rewritten:
- the `action` hand slots are rewritten (renamed to the new hand's joints when the hand changes); the arm
  slots, every other feature, the episodes, tasks and timestamps are copied;
- the episodes are replayed in order as one continuous session, as `lerobot-record` ran them (the
  retargeter's continuity and the safety state carry over);
- with another hand, the `observation.state` hand slots hold the new hand's command of the previous frame
  (what a position-controlled hand that tracks its command would report; the first frame: its neutral
  pose), since no measurement of that hand exists.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from tqdm.auto import tqdm

from lerobot_anydexrt.calibration.sim import VirtualClock
from lerobot_anydexrt.datasets.copying import (
    ACTION,
    STATE,
    dataset_features,
    read_recording,
    require_new_output,
    write_copy,
)
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import hand_for_side, load_hand, load_spec
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features as keys
from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import ReplayGlove

if TYPE_CHECKING:
    from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig

# Seconds past each frame time at which the replay reads the glove, so float rounding never hides a tick.
_TICK_EPS_S = 1e-6


@dataclass(frozen=True)
class ReretargetResult:
    root: Path
    hand: str
    episodes: int
    frames: int


def glove_inputs(
    action: np.ndarray, names: list[str], episode_index: np.ndarray, episodes: list[int], prefix: str = ""
) -> list[np.ndarray]:
    """Per episode, the fingertips (N_e, 5, 3) that produced each action (recorded in the same row);
    `prefix`: the side's key prefix in a two-handed recording (`left_`, `right_`)."""
    columns = [names.index(prefix + k) for k in keys.glove_keys()]
    return [action[episode_index == e][:, columns].astype(np.float64).reshape(-1, 5, 3) for e in episodes]


def recorded_palm(action: np.ndarray, names: list[str], prefix: str = "") -> float | None:
    """The operator's palm length the recording's size match used (`glove.palm_m`), None when it used none
    (or the dataset predates the key); one value for the whole dataset, which is replayed as one session."""
    if prefix + keys.PALM_KEY not in names:
        return None
    values = action[:, names.index(prefix + keys.PALM_KEY)].astype(np.float64)
    measured = values[values > 0]
    if measured.size == 0:
        return None
    if np.ptp(measured) > 1e-6:
        raise AnyDexRTError(
            "The episodes were recorded with operator palms of "
            f"{1000 * measured.min():.1f}-{1000 * measured.max():.1f} mm (several operators); re-retarget them apart "
            "or give one with --operator-palm-m."
        )
    return float(measured[0])


def replay_hand_actions(
    inputs: np.ndarray,
    fps: float,
    hand: str,
    artifact: Path | None,
    teleop_id: str | None,
    safety: SafetyConfig | None = None,
    progress: bool = True,
    operator_palm_m: float | None = None,
) -> np.ndarray:
    """Hand joint commands (N, D) of the teleoperator's pipeline fed `inputs` (N, 5, 3) at `fps`
    (`operator_palm_m`: the recording operator's palm, `--teleop.operator_palm_m`)."""
    clock = VirtualClock()
    config = AnyDexRTManusConfig(
        id=teleop_id,
        hand=hand,
        side=load_spec(hand).side,
        artifact=artifact,
        glove="sim",
        tracker="sim",
        operator_palm_m=operator_palm_m,
    )
    config.safety = safety or config.safety
    teleop = AnyDexRTManus(config)
    teleop.clock = clock
    teleop.connect()
    try:
        teleop.glove.stop()
        teleop.glove = ReplayGlove(inputs, fps, loop=False, clock=clock)
        teleop.glove.start()
        hand_keys = keys.hand_action_keys(teleop.hand)
        out = np.empty((len(inputs), len(hand_keys)))
        for k in tqdm(
            range(len(inputs)), desc=f"re-retarget to {teleop.hand.name}", unit="frame", disable=not progress
        ):
            clock.now = k / fps + _TICK_EPS_S
            action = teleop.get_action()
            out[k] = [action[key] for key in hand_keys]
    finally:
        teleop.disconnect()
    return out


def _features(src_features: dict[str, Any], old_hand: list[str], new_hand: list[str]) -> dict[str, Any]:
    """The source's features with the hand slots of `action` (and, for a new hand, of the state) renamed."""
    out = dict(src_features)
    for feature in (ACTION, STATE):
        names = [n for n in out[feature]["names"] if n not in old_hand]
        at = out[feature]["names"].index(old_hand[0])
        out[feature] = {
            **out[feature],
            "names": names[:at] + new_hand + names[at:],
            "shape": (len(names) + len(new_hand),),
        }
    return out


def _replace(vector: np.ndarray, names: list[str], old_hand: list[str], values: np.ndarray) -> np.ndarray:
    """`vector` with its `old_hand` slots replaced by `values` at the same position."""
    at = names.index(old_hand[0])
    keep = np.asarray([n not in old_hand for n in names])
    rest = vector[keep]
    return np.concatenate([rest[:at], values, rest[at:]]).astype(np.float32)


def reretarget_dataset(
    root: str | Path,
    hand: str,
    out: str | Path,
    artifact: str | Path | None = None,
    teleop_id: str | None = None,
    repo_id: str | None = None,
    safety: SafetyConfig | None = None,
    progress: bool = True,
    operator_palm_m: float | None = None,
    repair_glove: bool = False,
    side: str | None = None,
) -> ReretargetResult:
    """Write the dataset `root` with hand actions re-retargeted for `hand` as a new dataset at `out`.

    `side`: in a two-handed recording (`anydexrt_bi_*`), the side whose `left_` / `right_` keys to rewrite,
    with `hand`'s model of that side.

    `safety`: the teleoperator safety settings of the recording session (default: the teleoperator's);
    `operator_palm_m`: the recording operator's palm length, to match their hand to the retargeter's
    training hand (default: the one the recording's size match used, `glove.palm_m`); `repair_glove`: hold
    bad glove samples at the last good one instead of refusing the dataset (`validation.check_values`).
    """
    prefix = f"{side}_" if side else ""
    hand = hand_for_side(hand, side or load_spec(hand).side, "--side")
    require_new_output(out)  # before the replay, which takes a while
    rec = read_recording(root, prefix, repair_glove=repair_glove)
    columns, episodes = rec.columns, rec.episodes
    action_names, state_names = rec.names(ACTION), rec.names(STATE)
    inputs = glove_inputs(columns[ACTION], action_names, columns["episode_index"], episodes, prefix)
    new_hand = load_hand(hand)
    new_keys = [prefix + k for k in keys.hand_action_keys(new_hand)]
    palm = operator_palm_m if operator_palm_m is not None else recorded_palm(columns[ACTION], action_names, prefix)
    q = replay_hand_actions(
        np.concatenate(inputs),
        float(rec.dataset.fps),
        hand,
        Path(artifact) if artifact else None,
        teleop_id,
        safety,
        progress,
        palm,
    )

    # The replay ran the episodes in order as one session: row k of q is the k-th frame in that order, and
    # a new hand's state is the command of the frame before (its neutral pose first).
    order = np.concatenate([rec.episode_rows(e) for e in episodes])
    command, previous = np.empty_like(q), np.empty_like(q)
    command[order] = q
    previous[order] = np.concatenate([new_hand.neutral_q()[None], q[:-1]])
    old_keys = [n for n in action_names if n.startswith(prefix + "hand.")]
    same_hand = old_keys == new_keys

    def rewrite(i: int) -> dict[str, np.ndarray]:
        state = columns[STATE][i]
        return {
            ACTION: _replace(columns[ACTION][i], action_names, old_keys, command[i]),
            STATE: state.astype(np.float32) if same_hand else _replace(state, state_names, old_keys, previous[i]),
        }

    features = _features(dataset_features(rec), old_keys, new_keys)
    frames = write_copy(rec, out, repo_id or f"{rec.dataset.repo_id}_{Path(hand).stem}", features, rewrite, progress)
    return ReretargetResult(Path(out).expanduser(), hand, len(episodes), frames)
