"""A real `lerobot-record` SIGKILLed during episode 2: episode 1 is restored offline, the Hub never asked."""

import shutil

import numpy as np
import pyarrow.parquet as pq
import pytest

from lerobot_anydexrt.cli import main
from lerobot_anydexrt.datasets.local import DatasetError, open_local
from lerobot_anydexrt.datasets.recover import read_finished_episodes, recover_dataset
from lerobot_anydexrt.fault_injection import kill_during_episode


@pytest.fixture(scope="module")
def killed(tmp_path_factory):
    root = tmp_path_factory.mktemp("kill") / "run1"
    info = kill_during_episode(root, episode=2)
    assert info["total_episodes"] == 1  # killed in episode 2, as wanted
    return root, info


def test_what_lerobots_writer_leaves(killed):
    root, _ = killed
    assert not (root / "meta" / "episodes").exists()
    with pytest.raises(Exception, match="(?i)magic|footer|parquet"):
        pq.read_metadata(root / "data" / "chunk-000" / "file-000.parquet")


def test_the_plugins_tools_say_recover_and_never_reach_for_the_hub(killed, capsys):
    root, _ = killed
    with pytest.raises(DatasetError, match="anydexrt recover"):
        open_local(root)
    assert main(["reretarget", "--dataset", str(root), "--hand", "wuji", "--out", str(root.parent / "copy")]) == 2
    assert "anydexrt recover" in capsys.readouterr().err and not (root.parent / "copy").exists()


def test_recover_restores_every_finished_episode(killed, tmp_path):
    root, info = killed
    work = tmp_path / "run1"
    shutil.copytree(root, work)
    raw = read_finished_episodes(work, info)
    result = recover_dataset(work)
    assert (result.episodes, result.frames) == (1, info["total_frames"])
    assert result.damaged == tmp_path / "run1.damaged" and result.damaged.is_dir()
    ds = open_local(work)
    assert ds.num_episodes == 1 and ds.num_frames == info["total_frames"]
    table = ds.hf_dataset.with_format("numpy")
    np.testing.assert_array_equal(np.asarray(table["action"]), np.asarray(raw.column("action").to_pylist()))
    np.testing.assert_array_equal(np.asarray(table["observation.state"]), raw.column("observation.state").to_pylist())
    assert ds[10]["observation.images.sim"].shape == (3, 48, 64)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temporary folder left
    with pytest.raises(DatasetError, match="nothing to recover"):
        recover_dataset(work)
