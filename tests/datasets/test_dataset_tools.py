"""Dataset tools on bad input: bad glove values refused or repaired, damaged files one sentence, copies atomic."""

import json

import numpy as np
import pytest

from lerobot_anydexrt.cli import main
from lerobot_anydexrt.datasets import copying
from lerobot_anydexrt.datasets.local import DatasetError
from lerobot_anydexrt.datasets.reretarget import reretarget_dataset
from lerobot_anydexrt.fault_injection import plain_copy
from lerobot_anydexrt.fault_injection import synthetic_recording as make_recording

N_EPISODES, N_FRAMES = 2, 40  # what `synthetic_recording` writes


@pytest.mark.parametrize("value", [np.nan, np.inf, 1e6])
def test_bad_glove_values_are_refused_with_one_sentence_and_nothing_is_written(tmp_path, capsys, value):
    src = make_recording(tmp_path / "src", glove_fault=value)
    argv = ["reretarget", "--dataset", str(src), "--hand", "wuji", "--out", str(tmp_path / "copy")]
    assert main(argv) == 2
    err = _error(capsys)
    assert "30 frames of glove fingertips" in err and "--repair-glove" in err
    assert not (tmp_path / "copy").exists()


def test_repair_holds_the_last_good_glove_sample_and_the_copy_is_finite(tmp_path):
    src = make_recording(tmp_path / "src", glove_fault=np.nan)
    out = tmp_path / "copy"
    assert plain_copy(src, out, repair_glove=True) == N_EPISODES * N_FRAMES
    from lerobot_anydexrt.datasets.local import open_local
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features

    ds = open_local(out)
    action = np.asarray(ds.hf_dataset.with_format("numpy")["action"])
    assert np.all(np.isfinite(action))
    names = ds.meta.features["action"]["names"]
    glove = action[N_FRAMES : 2 * N_FRAMES, [names.index(k) for k in features.glove_keys()]]
    assert np.all(glove[5:35] == glove[4])  # held at frame 4 of episode 1
    stats = json.loads((out / "meta" / "stats.json").read_text())
    assert all(np.all(np.isfinite(v)) for f in stats.values() for v in f.values() if isinstance(v, list))


def test_non_finite_robot_data_is_never_repaired(tmp_path):
    src = make_recording(tmp_path / "src", state_fault=np.nan)
    with pytest.raises(DatasetError, match="non-finite observation.state values .* robot data is never guessed"):
        plain_copy(src, tmp_path / "copy", repair_glove=True)


@pytest.mark.parametrize(
    "damage, words",
    [
        (lambda root: (root / "meta" / "info.json").write_text("{not json"), "not valid JSON"),
        (lambda root: (root / "meta" / "info.json").write_text("[1, 2]"), "lacks the features"),
        (lambda root: _truncate(root / "data" / "chunk-000" / "file-000.parquet"), "has no footer"),
        (lambda root: _truncate(next((root / "meta" / "episodes").rglob("*.parquet"))), "has no footer"),
    ],
)
def test_damaged_files_give_one_sentence(tmp_path, capsys, damage, words):
    src = make_recording(tmp_path / "src")
    damage(src)
    assert main(["reretarget", "--dataset", str(src), "--hand", "wuji", "--out", str(tmp_path / "copy")]) == 2
    assert words in _error(capsys)


def _error(capsys):
    """The one error sentence on stderr (beside LeRobot's progress bars), and no traceback."""
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.startswith("error: ")]
    assert len(lines) == 1 and "Traceback" not in err
    return lines[0]


def _truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def test_an_interrupted_copy_leaves_nothing_behind_and_its_retry_succeeds(tmp_path, monkeypatch):
    src = make_recording(tmp_path / "src")
    out = tmp_path / "copy"
    saves = []

    def dies_in_episode_2(self, *a, **k):
        saves.append(1)
        if len(saves) == 2:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    real = LeRobotDataset.save_episode
    monkeypatch.setattr(LeRobotDataset, "save_episode", dies_in_episode_2)
    with pytest.raises(KeyboardInterrupt):
        plain_copy(src, out)
    monkeypatch.undo()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["src"]
    copying.partial_path(out).mkdir()  # what a SIGKILLed copy leaves: the retry is not blocked by it
    assert plain_copy(src, out) == N_EPISODES * N_FRAMES
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy", "src"]


def test_reretarget_refuses_bad_glove_before_replaying(tmp_path):
    src = make_recording(tmp_path / "src", glove_fault=1e6)
    with pytest.raises(DatasetError, match="beyond 0.45 m"):
        reretarget_dataset(src, "wuji", tmp_path / "out", progress=False)


def test_the_tools_choose_a_video_decoder_quietly_where_ffmpeg_is_missing(tmp_path, monkeypatch, caplog):
    import sys

    from lerobot_anydexrt.datasets.local import open_local, video_backend

    src = make_recording(tmp_path / "src")
    monkeypatch.setitem(sys.modules, "torchcodec", None)  # its import fails, as without FFmpeg's libraries
    assert video_backend() == "pyav"
    with caplog.at_level("WARNING"):
        assert len(open_local(src)) == N_EPISODES * N_FRAMES
    assert not [r for r in caplog.records if "torchcodec" in r.getMessage()]
