"""A real headless `lerobot-record` session on embedded defaults, read back, replayed on the mock robot.

Defaults: sim glove, sim tracker, mock arm, mock hand, Wuji, the simulated-operator retargeter (trained
once into the test cache). Two 2-second episodes at 30 fps keep it to a few tens of seconds.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features

BIN = Path(sys.executable).parent
REPO = "local/anydexrt_test"


def _run(args, timeout=600):
    out = subprocess.run(args, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL, env=os.environ.copy())
    assert out.returncode == 0, (out.stdout[-3000:], out.stderr[-3000:])
    return out


@pytest.fixture(scope="module")
def dataset_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("rec") / "run1"
    _run([
        str(BIN / "lerobot-record"), "--robot.type=anydexrt_flexiv_wuji", "--robot.id=rec_robot",
        "--teleop.type=anydexrt_manus", "--teleop.id=rec_glove",
        f"--dataset.repo_id={REPO}", f"--dataset.root={root}", "--dataset.num_episodes=2",
        "--dataset.episode_time_s=2", "--dataset.reset_time_s=0.5", "--dataset.fps=30",
        "--dataset.single_task=grasp cube", "--dataset.push_to_hub=false",
        "--display_data=false", "--play_sounds=false",
    ])
    return root


def test_recorded_dataset_loads_with_robot_actions_and_raw_glove_stream(dataset_root):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.hands import load_hand

    ds = LeRobotDataset(REPO, root=dataset_root)
    hand = load_hand("wuji")
    assert ds.num_episodes == 2 and ds.num_frames >= 2 * 30
    assert ds.meta.features["action"]["names"] == features.action_keys(hand)
    state_names = ds.meta.features["observation.state"]["names"]
    assert set(features.echo_keys()) <= set(state_names)
    table = ds.hf_dataset.with_format("numpy")
    state, action = table["observation.state"], table["action"]
    assert np.all(np.isfinite(state)) and np.all(np.isfinite(action))
    glove = state[:, [state_names.index(k) for k in features.glove_keys()]]
    assert np.ptp(glove[1:], axis=0).max() > 0.005  # the operator's fingertips moved and were recorded
    hand_cols = [features.action_keys(hand).index(k) for k in features.hand_action_keys(hand)]
    assert np.ptp(action[:, hand_cols], axis=0).max() > 0.05  # retargeting drove the hand


def test_dataset_glove_stream_replays_the_echo(dataset_root):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import dataset_glove_stream

    tips, fps = dataset_glove_stream(dataset_root, 1)
    ds = LeRobotDataset(REPO, root=dataset_root)
    table = ds.hf_dataset.with_format("numpy")
    names = ds.meta.features["observation.state"]["names"]
    ep = table["observation.state"][table["episode_index"] == 1]
    assert fps == 30 and tips.shape == (len(ep) - 1, 5, 3)
    np.testing.assert_allclose(tips[0].reshape(-1), ep[1, [names.index(k) for k in features.glove_keys()]])


def test_lerobot_replay_drives_the_mock_robot(dataset_root):
    _run([
        str(BIN / "lerobot-replay"), "--robot.type=anydexrt_flexiv_wuji", "--robot.id=rec_robot",
        f"--dataset.repo_id={REPO}", f"--dataset.root={dataset_root}", "--dataset.episode=0", "--play_sounds=false",
    ])
