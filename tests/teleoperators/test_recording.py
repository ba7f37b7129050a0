"""The whole LeRobot loop on embedded defaults through the real console scripts, with no step in between:
`lerobot-record` -> `lerobot-train` (ACT) -> `lerobot-rollout` of the checkpoint -> `anydexrt reretarget`.

Defaults: sim glove, sim tracker, mock arm, mock hand, Wuji, the simulated-operator retargeter (trained
once into the test cache), plus the robot's sim camera so an image policy (ACT) accepts the dataset.
Two 2-second episodes at 30 fps, 2 training steps of a tiny ACT and a 1 s rollout keep it to a few
minutes on 2 loaded cores.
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


def test_recorded_dataset_holds_robot_state_commands_raw_glove_stream_and_camera(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.hands import load_hand

    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    hand = load_hand("wuji")
    assert recorded["episodes"] == ds.num_episodes == 2 and ds.num_frames >= 2 * 30
    # The state is the robot's own, every key a `.pos` (what lerobot-rollout builds a policy's state from).
    state_names = ds.meta.features["observation.state"]["names"]
    assert state_names == features.observation_keys(hand) and all(k.endswith(".pos") for k in state_names)
    # The action is the command (all `.pos`), then the raw operator data (none `.pos`, dropped by rollout).
    action_names = ds.meta.features["action"]["names"]
    assert action_names == features.action_keys(hand) + features.operator_keys()
    assert [k for k in action_names if k.endswith(".pos")] == features.action_keys(hand)
    assert recorded["features"]["observation.images.sim"] == (48, 64, 3)
    table = numeric_columns(ds)
    state, action = table["observation.state"], table["action"]
    assert np.all(np.isfinite(state)) and np.all(np.isfinite(action))
    glove = action[:, [action_names.index(k) for k in features.glove_keys()]]
    assert np.ptp(glove, axis=0).max() > 0.005  # the operator's fingertips moved and were recorded
    hand_cols = [action_names.index(k) for k in features.hand_action_keys(hand)]
    assert np.ptp(action[:, hand_cols], axis=0).max() > 0.05  # retargeting drove the hand
    assert recorded["retargeted_hz"] > 20 and recorded["hand_moving_fraction"] > 0.2
    assert ds[5]["observation.images.sim"].shape == (3, 48, 64)


def test_quaternions_never_flip_sign_between_frames_of_an_episode(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    table = numeric_columns(ds)
    quat_keys = [f"ee.{axis}.pos" for axis in ("qw", "qx", "qy", "qz")]
    for vector in ("observation.state", "action"):
        names = ds.meta.features[vector]["names"]
        for episode in (0, 1):
            q = table[vector][table["episode_index"] == episode][:, [names.index(k) for k in quat_keys]]
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-5)
            assert np.all(np.sum(q[1:] * q[:-1], axis=1) > 0), f"{vector} quaternion flips sign in episode {episode}"


def test_dataset_glove_stream_replays_the_recorded_fingertips(recorded):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import dataset_glove_stream

    tips, fps = dataset_glove_stream(recorded["root"], 1)
    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    table = numeric_columns(ds)
    names = ds.meta.features["action"]["names"]
    ep = table["action"][table["episode_index"] == 1]
    assert fps == 30 and tips.shape == (len(ep), 5, 3)
    np.testing.assert_allclose(tips[3].reshape(-1), ep[3, [names.index(k) for k in features.glove_keys()]])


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


def train_act(root, out):
    """ACT trained by `lerobot-train` on the recording as written: a random backbone (no download), a tiny
    transformer, 2 CPU steps; returns the checkpoint."""
    run_script(
        [
            lerobot_script("lerobot-train"),
            f"--dataset.repo_id={DEMO_REPO_ID}",
            f"--dataset.root={root}",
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
            "--steps=2",
            "--save_freq=2",
            "--batch_size=2",
            "--num_workers=0",
            "--log_freq=1",
            "--wandb.enable=false",
            f"--output_dir={out}",
        ]
    )
    return out / "checkpoints" / "last" / "pretrained_model"


@pytest.fixture(scope="module")
def checkpoint(recorded, tmp_path_factory):
    return train_act(recorded["root"], tmp_path_factory.mktemp("train") / "act")


def test_lerobot_train_writes_an_act_checkpoint_of_the_robot_state(checkpoint):
    import json

    config = json.loads((checkpoint / "config.json").read_text())
    assert (checkpoint / "model.safetensors").is_file()
    assert config["input_features"]["observation.state"]["shape"] == [34]  # 7 arm joints, 7 TCP, 20 hand joints


def roll_out(checkpoint, robot_args):
    """`lerobot-rollout` of `checkpoint` for 1 s on the robot `robot_args` name; checks it ran to the end."""
    out = run_script(
        [
            lerobot_script("lerobot-rollout"),
            "--strategy.type=base",
            *robot_args,
            f"--policy.path={checkpoint}",
            "--policy.device=cpu",
            "--duration=1",
            "--fps=30",
            "--task=grasp cube",
            "--play_sounds=false",
        ]
    )
    log = out.stdout + out.stderr
    assert "Base strategy control loop started" in log and "Rollout finished" in log
    assert "Traceback" not in log and "must match the size" not in log


@pytest.mark.parametrize("hand", ["mock", "can_sim"])
def test_lerobot_rollout_runs_the_checkpoint_on_the_robot(checkpoint, hand):
    roll_out(checkpoint, ["--robot.type=anydexrt_flexiv_wuji", f"--robot.hand={hand}", "--robot.sim_camera=true"])


def test_anydexrt_reretarget_reads_the_recording_as_lerobot_wrote_it(recorded, tmp_path):
    """The console script on the recording: the same hand and retargeter follow its hand commands. Not frame for
    frame: the live loop's velocity limits and smoothing ran on wall-clock steps and through the unrecorded
    reset phase, the replay on the frame times (exact replay on a stepped clock: tests/calibration)."""
    import sys
    from pathlib import Path

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    out = tmp_path / "again"
    anydexrt = str(Path(sys.executable).parent / "anydexrt")
    run_script([anydexrt, "reretarget", "--dataset", recorded["root"], "--hand", "wuji", "--out", str(out)])
    src, dst = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"]), LeRobotDataset(DEMO_REPO_ID + "_wuji", root=out)
    assert dst.meta.features["action"]["names"] == src.meta.features["action"]["names"]
    a, b = numeric_columns(src)["action"], numeric_columns(dst)["action"]
    names = src.meta.features["action"]["names"]
    hand = [i for i, k in enumerate(names) if k.startswith("hand.")]
    copied = [i for i in range(len(names)) if i not in hand]
    assert a.shape == b.shape
    np.testing.assert_array_equal(b[:, copied], a[:, copied])  # arm command and operator data
    assert_replay_follows(a[:, hand], b[:, hand])


def assert_replay_follows(recorded_q: np.ndarray, replayed_q: np.ndarray) -> None:
    """The replayed hand commands (T, J) follow the recorded ones: the hand moved, and the replay's mean error is
    a small part of that motion (not frame for frame: the live loop ran on wall-clock steps)."""
    motion = np.abs(recorded_q - recorded_q.mean(axis=0)).mean()
    assert motion > 0.01 and np.abs(replayed_q - recorded_q).mean() < 0.2 * motion


# The left hand and both hands through the same scripts: (lerobot-record devices, lerobot-rollout robot).
SIDED_DEVICES = {
    "left": (
        ("--robot.type=anydexrt_flexiv_wuji", "--robot.side=left", "--robot.sim_camera=true")
        + ("--teleop.type=anydexrt_manus", "--teleop.side=left"),
        ("--robot.type=anydexrt_flexiv_wuji", "--robot.side=left", "--robot.sim_camera=true"),
    ),
    "both": (
        ("--robot.type=anydexrt_bi_flexiv_wuji", "--robot.left.sim_camera=true", "--teleop.type=anydexrt_bi_manus"),
        ("--robot.type=anydexrt_bi_flexiv_wuji", "--robot.left.sim_camera=true"),
    ),
}


@pytest.fixture(scope="module", params=sorted(SIDED_DEVICES))
def sided(request, tmp_path_factory):
    """One 2-second episode recorded with the left hand or both hands, and ACT trained on it."""
    record_devices, _ = SIDED_DEVICES[request.param]
    rec = record_demo(
        tmp_path_factory.mktemp(f"rec_{request.param}") / "run", episodes=1, episode_s=2.0, devices=record_devices
    )
    return request.param, rec, train_act(rec["root"], tmp_path_factory.mktemp(f"train_{request.param}") / "act")


def test_left_and_two_handed_recordings_train_and_roll_out_like_the_right_hand(sided):
    import json

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.hands import load_hand

    which, recorded, checkpoint = sided
    ds = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    sides = {"left": [("", "wuji_left")], "both": [("left_", "wuji_left"), ("right_", "wuji")]}[which]
    state, action = [], []
    for prefix, hand in sides:
        state += [prefix + k for k in features.observation_keys(load_hand(hand))]
        action += [prefix + k for k in features.action_keys(load_hand(hand)) + features.operator_keys()]
    assert ds.meta.features["observation.state"]["names"] == state
    assert ds.meta.features["action"]["names"] == action
    table = numeric_columns(ds)
    for prefix, hand in sides:  # every hand was driven by its own glove
        cols = [action.index(prefix + k) for k in features.hand_action_keys(load_hand(hand))]
        assert np.ptp(table["action"][:, cols], axis=0).max() > 0.05, f"{prefix or which} hand did not move"
    assert recorded["retargeted_hz"] > 20 and recorded["hand_moving_fraction"] > 0.2
    config = json.loads((checkpoint / "config.json").read_text())
    assert config["input_features"]["observation.state"]["shape"] == [len(state)]
    roll_out(checkpoint, SIDED_DEVICES[which][1])


def test_two_handed_recording_re_retargets_each_side(sided, tmp_path):
    """`anydexrt reretarget --side left` rewrites the left hand of a two-handed recording from its raw glove
    stream and keeps everything else, the right hand bit for bit. The replay steps the safety pipeline at the
    nominal frame period, so it follows the left hand's recorded commands as the one-handed replay does."""
    import sys
    from pathlib import Path

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    which, recorded, _ = sided
    if which != "both":
        pytest.skip("a one-handed recording has no side to pick")
    anydexrt = str(Path(sys.executable).parent / "anydexrt")
    out = tmp_path / "left_again"
    args = [anydexrt, "reretarget", "--dataset", recorded["root"], "--hand", "wuji", "--side", "left"]
    run_script([*args, "--out", str(out)])
    src = LeRobotDataset(DEMO_REPO_ID, root=recorded["root"])
    dst = LeRobotDataset(DEMO_REPO_ID + "_wuji_left", root=out)
    names = src.meta.features["action"]["names"]
    assert dst.meta.features["action"]["names"] == names
    a, b = numeric_columns(src)["action"], numeric_columns(dst)["action"]
    left_hand = np.array([k.startswith("left_hand.") for k in names])
    np.testing.assert_array_equal(b[:, ~left_hand], a[:, ~left_hand])
    assert_replay_follows(a[:, left_hand], b[:, left_hand])
