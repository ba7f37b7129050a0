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
    run_script(
        [
            lerobot_script("lerobot-replay"),
            "--robot.type=anydexrt_flexiv_wuji",
            "--robot.id=demo_robot",
            f"--dataset.repo_id={DEMO_REPO_ID}",
            f"--dataset.root={recorded['root']}",
            "--dataset.episode=0",
            "--play_sounds=false",
        ]
    )


@pytest.fixture(scope="module")
def training_copy(recorded, tmp_path_factory):
    from lerobot_anydexrt.cli import main

    out = tmp_path_factory.mktemp("train") / "run1_train"
    assert main(["training-copy", "--dataset", str(recorded["root"]), "--out", str(out)]) == 0
    return out


def test_training_copy_moves_the_operator_echo_out_of_the_state(recorded, training_copy, capsys):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.cli import main
    from lerobot_anydexrt.hands import load_hand

    src = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    dst = LeRobotDataset(DEMO_REPO_ID + "_train", root=training_copy)
    robot_keys = [k for k in features.observation_keys(load_hand("wuji")) if k not in features.echo_keys()]
    assert dst.meta.features["observation.state"]["names"] == robot_keys
    assert dst.meta.features["observation.operator"]["names"] == features.echo_keys()
    assert (dst.num_episodes, dst.num_frames) == (src.num_episodes, src.num_frames)
    table = lambda ds: ds.hf_dataset.with_format("numpy")  # noqa: E731
    a, b = table(src), table(dst)
    names = src.meta.features["observation.state"]["names"]
    robot, echo = [names.index(k) for k in robot_keys], [names.index(k) for k in features.echo_keys()]
    state = np.stack(a["observation.state"])
    np.testing.assert_array_equal(np.stack(b["observation.state"]), state[:, robot])
    np.testing.assert_array_equal(np.stack(b["observation.operator"]), state[:, echo])
    for key in ("action", "timestamp", "episode_index"):
        np.testing.assert_array_equal(np.asarray(b[key]), np.asarray(a[key]))
    # The statistics a policy normalises with are those of the slots it is given (LeRobot's writer).
    np.testing.assert_allclose(
        dst.meta.stats["observation.state"]["mean"], state[:, robot].mean(axis=0), rtol=1e-5, atol=1e-6
    )
    np.testing.assert_allclose(dst.meta.stats["observation.operator"]["max"], state[:, echo].max(axis=0), rtol=1e-6)
    np.testing.assert_array_equal(dst[7]["observation.images.sim"].numpy(), src[7]["observation.images.sim"].numpy())
    # The copy holds no echo in its state, so it cannot be copied again.
    assert main(["training-copy", "--dataset", str(training_copy), "--out", str(training_copy.parent / "again")]) == 2
    assert "has no operator echo" in capsys.readouterr().err
    # An existing output folder is refused, and left as it was.
    before = sorted(p.relative_to(training_copy) for p in training_copy.rglob("*"))
    assert main(["training-copy", "--dataset", str(recorded["root"]), "--out", str(training_copy)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert sorted(p.relative_to(training_copy) for p in training_copy.rglob("*")) == before


def test_lerobot_train_runs_act_on_the_training_copy(training_copy, tmp_path):
    """ACT with a randomly initialised backbone (no download), a tiny transformer, 3 CPU steps, a checkpoint."""
    out = tmp_path / "act"
    run_script(
        [
            lerobot_script("lerobot-train"),
            f"--dataset.repo_id={DEMO_REPO_ID}_train",
            f"--dataset.root={training_copy}",
            "--policy.type=act",
            "--policy.device=cpu",
            "--policy.push_to_hub=false",
            "--policy.pretrained_backbone_weights=null",
            "--policy.chunk_size=10",
            "--policy.n_action_steps=10",
            "--policy.dim_model=64",
            "--policy.dim_feedforward=128",
            "--policy.n_encoder_layers=1",
            "--policy.n_decoder_layers=1",
            "--policy.use_vae=false",
            "--steps=3",
            "--save_freq=3",
            "--batch_size=2",
            "--num_workers=0",
            "--log_freq=1",
            "--wandb.enable=false",
            f"--output_dir={out}",
        ]
    )
    model = out / "checkpoints" / "last" / "pretrained_model"
    assert (model / "model.safetensors").is_file() and (model / "config.json").is_file()
