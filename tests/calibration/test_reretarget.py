"""Re-retargeting a recorded dataset: same hand and artifact reproduce the recorded actions; another hand renames."""

import json

import numpy as np
import pytest

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features as keys

from .conftest import EPISODES, REPO

# Frames after an episode's last action within which the smoothing transient of the held input decays
# (smoothing_alpha 0.5 halves it every frame).


def _table(root):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    ds = LeRobotDataset(REPO, root=root)
    table = ds.hf_dataset.with_format("numpy")
    return ds, {k: np.asarray(table[k]) for k in table.column_names}


def test_same_hand_and_artifact_reproduce_the_recorded_actions(recorded, tmp_path):
    from lerobot_anydexrt.datasets.reretarget import reretarget_dataset
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig

    root, folder = recorded
    out = tmp_path / "same"
    result = reretarget_dataset(
        root, "wuji", out, artifact=store.artifact_dir(folder, "wuji"), safety=SafetyConfig(), progress=False
    )
    assert (result.episodes, result.frames) == (len(EPISODES), sum(EPISODES))
    src, a = _table(root)
    dst, b = _table(out)
    assert dst.meta.features == src.meta.features
    for column in ("timestamp", "frame_index", "episode_index", "task_index", "observation.state"):
        np.testing.assert_array_equal(a[column], b[column])
    assert list(dst.meta.tasks.index) == list(src.meta.tasks.index)
    hand_cols = [src.meta.features["action"]["names"].index(n) for n in keys.hand_action_keys(load_hand("wuji"))]
    recorded_q, replayed_q = a["action"][:, hand_cols], b["action"][:, hand_cols]
    assert np.ptp(recorded_q, axis=0).max() > 0.05  # the hand moved
    assert len(np.unique(recorded_q.round(4), axis=0)) > 10  # engage, velocity-limited motion, smoothing
    # Each action row holds the glove frame that produced it, so the replay reproduces every frame.
    np.testing.assert_allclose(replayed_q, recorded_q, atol=1e-5)
    operator = [src.meta.features["action"]["names"].index(n) for n in keys.operator_keys()]
    np.testing.assert_array_equal(a["action"][:, :7], b["action"][:, :7])  # arm actions copied
    np.testing.assert_array_equal(a["action"][:, operator], b["action"][:, operator])  # operator data copied
    # the session measured the operator's palm on its first glove frame, and the replay matched it
    palm = a["action"][:, src.meta.features["action"]["names"].index(keys.PALM_KEY)]
    assert 0.07 < palm[0] == palm.max() == palm[-1] < 0.12


def test_the_recorded_palm_is_one_per_dataset():
    from lerobot_anydexrt.datasets.reretarget import recorded_palm
    from lerobot_anydexrt.errors import AnyDexRTError

    names = ["glove.thumb.x", keys.PALM_KEY]
    assert recorded_palm(np.array([[0.0, 0.0], [0.1, 0.09], [0.1, 0.09]]), names) == pytest.approx(0.09)
    assert recorded_palm(np.zeros((3, 2)), names) is None  # not size-matched
    assert recorded_palm(np.zeros((3, 1)), names[:1]) is None  # recorded before the key existed
    with pytest.raises(AnyDexRTError, match="several operators"):
        recorded_palm(np.array([[0.0, 0.09], [0.0, 0.08]]), names)


def test_refuses_datasets_without_glove_stream_and_existing_output(recorded, tmp_path):
    from lerobot_anydexrt.datasets.reretarget import reretarget_dataset
    from lerobot_anydexrt.errors import AnyDexRTError

    root, _ = recorded
    with pytest.raises(AnyDexRTError, match="already exists"):
        reretarget_dataset(root, "wuji", root)
    with pytest.raises(AnyDexRTError, match="not a LeRobotDataset"):
        reretarget_dataset(tmp_path, "wuji", tmp_path / "out")
    info = json.loads((root / "meta" / "info.json").read_text())
    names = info["features"]["action"]["names"]
    info["features"]["action"]["names"] = [n for n in names if not n.startswith("glove.")]
    other = tmp_path / "plain"
    (other / "meta").mkdir(parents=True)
    (other / "meta" / "info.json").write_text(json.dumps(info))
    with pytest.raises(AnyDexRTError, match="no raw glove stream"):
        reretarget_dataset(other, "wuji", tmp_path / "out")


def test_reretarget_to_another_hand_renames_hand_slots(recorded, allegro_artifact, tmp_path, capsys):
    from lerobot_anydexrt.cli import main
    from lerobot_anydexrt.hands import load_hand

    root, _ = recorded
    out = tmp_path / "allegro"
    assert (
        main(
            [
                "reretarget",
                "--dataset",
                str(root),
                "--hand",
                "allegro",
                "--artifact",
                str(allegro_artifact),
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert f"re-retargeted 2 episodes ({sum(EPISODES)} frames) to allegro: {out}" in capsys.readouterr().out
    src, a = _table(root)
    dst, b = _table(out)
    allegro = load_hand("allegro")
    assert dst.meta.features["action"]["names"] == keys.action_keys(allegro) + keys.operator_keys()
    state_names = dst.meta.features["observation.state"]["names"]
    assert state_names == keys.observation_keys(allegro)
    assert (dst.num_episodes, dst.num_frames) == (src.num_episodes, src.num_frames)
    np.testing.assert_array_equal(a["timestamp"], b["timestamp"])
    hand_q = b["action"][:, 7 : 7 + allegro.dof]
    assert (
        np.all(np.isfinite(hand_q))
        and np.all(hand_q >= allegro.lower - 1e-6)
        and np.all(hand_q <= allegro.upper + 1e-6)
    )
    # The state's hand slots hold the new hand's previous command; the glove stream is copied unchanged.
    hand_state = b["observation.state"][:, [state_names.index(k) for k in keys.hand_action_keys(allegro)]]
    np.testing.assert_allclose(hand_state[1:], hand_q[:-1], atol=1e-6)
    glove = [dst.meta.features["action"]["names"].index(k) for k in keys.glove_keys()]
    src_glove = [src.meta.features["action"]["names"].index(k) for k in keys.glove_keys()]
    np.testing.assert_array_equal(b["action"][:, glove], a["action"][:, src_glove])


def test_the_operator_palm_of_the_recording_changes_the_replayed_hand(recorded):
    from lerobot_anydexrt.datasets.reretarget import replay_hand_actions
    from lerobot_anydexrt.errors import AnyDexRTError
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import SafetyConfig

    _, folder = recorded
    artifact = store.artifact_dir(folder, "wuji")
    palm = Retargeter.load(artifact).palm_length_m
    assert palm is not None  # a calibration knows its operator's hand
    inputs = np.tile(
        np.array([[0.03, 0.06, 0.08], [0.01, 0.03, 0.17], [0.01, 0.0, 0.18], [0.01, -0.02, 0.17], [0.01, -0.04, 0.15]]),
        (40, 1, 1),
    )

    def replay(palm_m):
        return replay_hand_actions(inputs, 30.0, "wuji", artifact, None, SafetyConfig(), False, operator_palm_m=palm_m)

    same, smaller = replay(palm), replay(0.8 * palm)
    np.testing.assert_allclose(same, replay(None), atol=1e-9)  # the operator's own hand: nothing to scale
    assert np.abs(smaller - same).max() > 1e-3
    with pytest.raises(AnyDexRTError, match="operator_palm_m"):
        replay(85.0)
