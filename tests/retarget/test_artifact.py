"""Artifacts: save/load round trip with identical outputs, and every damaged case refused with ArtifactError."""

from __future__ import annotations

import json
import pickle
import shutil

import numpy as np
import pytest

from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE, WEIGHTS_FILE
from tests.retarget._fixtures import human_frames, untrained_retargeter


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    r, _ = untrained_retargeter()
    return r, r.save(tmp_path_factory.mktemp("artifact") / "wuji")


@pytest.fixture
def copy(saved, tmp_path):
    target = tmp_path / "copy"
    shutil.copytree(saved[1], target)
    return target


def test_round_trip_gives_identical_outputs(saved, monkeypatch):
    r, path = saved

    def no_pickle(*args, **kwargs):
        raise AssertionError("loading an artifact must not unpickle anything")

    monkeypatch.setattr(pickle, "load", no_pickle)
    monkeypatch.setattr(pickle, "loads", no_pickle)
    loaded = Retargeter.load(path)
    x = human_frames(40, seed=3)
    np.testing.assert_array_equal(loaded.map_fingertips(x), r.map_fingertips(x))
    np.testing.assert_array_equal(loaded.contact(x), r.contact(x))
    np.testing.assert_array_equal(loaded.retarget_batch(x), r.retarget_batch(x))
    r.reset()
    loaded.reset()
    np.testing.assert_array_equal(np.stack([loaded.retarget(f) for f in x]), np.stack([r.retarget(f) for f in x]))


def test_manifest_records_what_the_artifact_is(saved):
    _, path = saved
    manifest = json.loads((path / MANIFEST_FILE).read_text())
    assert manifest["format_version"] == 1
    assert manifest["hand"]["name"] == "wuji" and len(manifest["hand"]["urdf_hash"]) == 64
    assert set(manifest["normalization"]) == {"human", "robot"}
    assert manifest["solver"]["table"] == {"sampler": "human_like", "n": 20_000, "seed": 0}
    assert manifest["solver"]["table_key"]
    assert manifest["training"]["losses_per_epoch"] == [{"epoch": 1, "total": 1.0}]
    assert {"lerobot_anydexrt", "torch", "numpy"} <= set(manifest["versions"])
    header_len = int.from_bytes((path / WEIGHTS_FILE).read_bytes()[:8], "little")
    header = json.loads((path / WEIGHTS_FILE).read_bytes()[8 : 8 + header_len])
    assert "mapper.net.w0" in header and "classifier.net.w0" in header and "pinch.1.q" in header


def _edit_manifest(path, change):
    manifest = json.loads((path / MANIFEST_FILE).read_text())
    change(manifest)
    (path / MANIFEST_FILE).write_text(json.dumps(manifest))


def test_another_hand_is_refused(copy):
    from lerobot_anydexrt.hands import load_hand

    with pytest.raises(ArtifactError, match="trained for hand 'wuji'"):
        Retargeter.load(copy, hand=load_hand("leap"))
    _edit_manifest(copy, lambda m: m["hand"].update(urdf_hash="0" * 64))
    with pytest.raises(ArtifactError, match="URDF hash"):
        Retargeter.load(copy)


def test_truncated_weights_are_refused(copy):
    weights = copy / WEIGHTS_FILE
    weights.write_bytes(weights.read_bytes()[:1000])
    with pytest.raises(ArtifactError, match="damaged or truncated"):
        Retargeter.load(copy)


def test_a_flipped_byte_is_refused(copy):
    weights = copy / WEIGHTS_FILE
    data = bytearray(weights.read_bytes())
    data[-10] ^= 0xFF
    weights.write_bytes(bytes(data))
    with pytest.raises(ArtifactError, match="damaged"):
        Retargeter.load(copy)


@pytest.mark.parametrize("name", [WEIGHTS_FILE, MANIFEST_FILE])
def test_missing_files_are_refused(copy, name):
    (copy / name).unlink()
    with pytest.raises(ArtifactError, match="missing"):
        Retargeter.load(copy)


def test_missing_directory_is_refused(tmp_path):
    with pytest.raises(ArtifactError, match="No artifact directory"):
        Retargeter.load(tmp_path / "nothing")


def test_unknown_version_and_broken_json_are_refused(copy):
    _edit_manifest(copy, lambda m: m.update(format_version=99))
    with pytest.raises(ArtifactError, match="format version 99"):
        Retargeter.load(copy)
    (copy / MANIFEST_FILE).write_text("{not json")
    with pytest.raises(ArtifactError, match="not valid JSON"):
        Retargeter.load(copy)


def test_malformed_statistics_are_refused(copy):
    _edit_manifest(copy, lambda m: m["normalization"].update(human={"center": [1, 2]}))
    with pytest.raises(ArtifactError, match="malformed"):
        Retargeter.load(copy)


def test_the_training_hand_size_survives_the_round_trip_and_a_bad_one_is_refused(tmp_path):
    r, trained = untrained_retargeter()
    trained.palm_length_m = 0.085
    path = Retargeter.from_trained(trained, r.hand, templates=r.templates).save(tmp_path / "sized")
    assert Retargeter.load(path).palm_length_m == pytest.approx(0.085)
    _edit_manifest(path, lambda m: m["human"].update(palm_length_m=85.0))
    with pytest.raises(ArtifactError, match="malformed"):
        Retargeter.load(path)


def _tamper(copy, change):
    """Rewrite the weights with `change(tensors)` applied and the manifest's hash recomputed (a tampered file)."""
    import hashlib

    from safetensors.numpy import load_file, save_file

    weights = copy / WEIGHTS_FILE
    tensors = load_file(str(weights))
    change(tensors)
    save_file(tensors, str(weights))
    manifest = json.loads((copy / MANIFEST_FILE).read_text())
    manifest["weights_sha256"] = hashlib.sha256(weights.read_bytes()).hexdigest()
    (copy / MANIFEST_FILE).write_text(json.dumps(manifest))


def test_non_finite_weights_are_refused_at_load(copy):
    _tamper(copy, lambda t: t["mapper.net.w0"].__setitem__((0, 0, 0), np.nan))
    with pytest.raises(ArtifactError, match="non-finite values in mapper.net.w0"):
        Retargeter.load(copy)


def test_pinch_templates_outside_the_joint_limits_are_refused_at_load(copy):
    _tamper(copy, lambda t: t["pinch.1.q"].__iadd__(50.0))
    with pytest.raises(ArtifactError, match="outside the hand's joint limits"):
        Retargeter.load(copy)
