"""A real headless `lerobot-record` session on embedded defaults, read back, replayed, trained on.

Defaults: sim glove, sim tracker, mock arm, mock hand, Wuji, the simulated-operator retargeter (trained
once into the test cache), plus the robot's sim camera so an image policy (ACT) accepts the dataset.
Two 2-second episodes at 30 fps keep it to about a minute on 2 loaded cores.
"""

import numpy as np
import pytest

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features
from lerobot_anydexrt.teleoperators.anydexrt_manus.demo_record import (
    DEMO_REPO_ID,
    lerobot_script,
    numeric_columns,
    record_demo,
    run_script,
)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    return record_demo(tmp_path_factory.mktemp("rec") / "run1", episodes=2, episode_s=2.0, fps=30)


def test_recorded_dataset_loads_with_robot_actions_raw_glove_stream_and_camera(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.hands import load_hand

    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    hand = load_hand("wuji")
    assert recorded["episodes"] == ds.num_episodes == 2 and ds.num_frames >= 2 * 30
    assert ds.meta.features["action"]["names"] == features.action_keys(hand)
    assert recorded["features"]["observation.images.sim"] == (48, 64, 3)
    state_names = ds.meta.features["observation.state"]["names"]
    assert set(features.echo_keys()) <= set(state_names)
    table = numeric_columns(ds)
    state, action = table["observation.state"], table["action"]
    assert np.all(np.isfinite(state)) and np.all(np.isfinite(action))
    glove = state[:, [state_names.index(k) for k in features.glove_keys()]]
    assert np.ptp(glove[1:], axis=0).max() > 0.005  # the operator's fingertips moved and were recorded
    hand_cols = [features.action_keys(hand).index(k) for k in features.hand_action_keys(hand)]
    assert np.ptp(action[:, hand_cols], axis=0).max() > 0.05  # retargeting drove the hand
    assert recorded["retargeted_hz"] > 20 and recorded["hand_moving_fraction"] > 0.2
    assert ds[5]["observation.images.sim"].shape == (3, 48, 64)


def test_dataset_glove_stream_replays_the_echo(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import dataset_glove_stream

    tips, fps = dataset_glove_stream(recorded["root"], 1)
    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    table = numeric_columns(ds)
    names = ds.meta.features["observation.state"]["names"]
    ep = table["observation.state"][table["episode_index"] == 1]
    assert fps == 30 and tips.shape == (len(ep) - 1, 5, 3)
    np.testing.assert_allclose(tips[0].reshape(-1), ep[1, [names.index(k) for k in features.glove_keys()]])


def test_lerobot_replay_drives_the_mock_robot(recorded):
    run_script([
        lerobot_script("lerobot-replay"), "--robot.type=anydexrt_flexiv_wuji", "--robot.id=demo_robot",
        f"--dataset.repo_id={DEMO_REPO_ID}", f"--dataset.root={recorded['root']}", "--dataset.episode=0",
        "--play_sounds=false",
    ])


def test_lerobot_train_runs_act_on_the_recording(recorded, tmp_path):
    """ACT with a randomly initialised backbone (no download), a tiny transformer, 3 CPU steps, a checkpoint."""
    out = tmp_path / "act"
    run_script([
        lerobot_script("lerobot-train"), f"--dataset.repo_id={DEMO_REPO_ID}", f"--dataset.root={recorded['root']}",
        "--policy.type=act", "--policy.device=cpu", "--policy.push_to_hub=false",
        "--policy.pretrained_backbone_weights=null", "--policy.chunk_size=10", "--policy.n_action_steps=10",
        "--policy.dim_model=64", "--policy.dim_feedforward=128", "--policy.n_encoder_layers=1",
        "--policy.n_decoder_layers=1", "--policy.use_vae=false", "--steps=3", "--save_freq=3", "--batch_size=2",
        "--num_workers=0", "--log_freq=1", "--wandb.enable=false", f"--output_dir={out}",
    ])
    model = out / "checkpoints" / "last" / "pretrained_model"
    assert (model / "model.safetensors").is_file() and (model / "config.json").is_file()
