"""Which retargeter the teleoperator loads: a stale cached default is rebuilt, a user's artifact never is."""

import pytest

from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE
from lerobot_anydexrt.teleoperators.anydexrt_manus import artifact
from lerobot_anydexrt.teleoperators.anydexrt_manus.config_anydexrt_manus import AnyDexRTManusConfig


@pytest.fixture
def fake_build(monkeypatch):
    """Replace training by writing a manifest; count the builds."""
    builds = []

    def build(hand, preset, seed, out):
        out.mkdir(parents=True, exist_ok=True)
        (out / MANIFEST_FILE).write_text("{}")
        builds.append(out)
        return out

    monkeypatch.setattr(artifact, "build_default_artifact", build)
    return builds


def test_a_stale_default_is_rebuilt_once(tmp_path, fake_build, monkeypatch):
    config = AnyDexRTManusConfig(default_retargeter=True, id="op")
    default = artifact.default_artifact_dir(config.hand, config.glove_preset, config.seed)
    default.mkdir(parents=True, exist_ok=True)
    (default / MANIFEST_FILE).write_text('{"format_version": 0}')
    loads = []

    def load(path, hand=None):
        loads.append(path)
        if len(loads) == 1:
            raise ArtifactError("written by an older version")
        return "retargeter"

    monkeypatch.setattr(Retargeter, "load", staticmethod(load))
    assert artifact.load_retargeter(config, tmp_path, "op", hand=None) == "retargeter"
    assert fake_build == [default] and loads == [default, default]


def test_a_users_artifact_error_is_not_papered_over(tmp_path, fake_build, monkeypatch):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / MANIFEST_FILE).write_text("{}")
    config = AnyDexRTManusConfig(default_retargeter=True, id="op", artifact=str(mine))

    def load(path, hand=None):
        raise ArtifactError("this artifact is for another hand")

    monkeypatch.setattr(Retargeter, "load", staticmethod(load))
    with pytest.raises(ArtifactError, match="another hand"):
        artifact.load_retargeter(config, tmp_path, "op", hand=None)
    assert fake_build == []


def test_a_calibration_that_no_longer_loads_names_the_retrain_command(tmp_path, fake_build, monkeypatch):
    from lerobot_anydexrt.calibration import store

    config = AnyDexRTManusConfig(default_retargeter=True, id="alice")
    calibrated = store.artifact_dir(store.calibration_folder(tmp_path, "alice"), config.hand)
    calibrated.mkdir(parents=True)
    (calibrated / MANIFEST_FILE).write_text("{}")

    def load(path, hand=None):
        raise ArtifactError("The solver table no longer matches; re-train the retargeter.")

    monkeypatch.setattr(Retargeter, "load", staticmethod(load))
    with pytest.raises(ArtifactError, match=f"anydexrt train --from-calibration alice --hand {config.hand}"):
        artifact.load_retargeter(config, tmp_path, "alice", hand=None)
    assert fake_build == [] and (calibrated / MANIFEST_FILE).is_file()
