"""The calibration folder: staged replacement keeps the previous calibration until the new one is whole."""

import json

import pytest

from lerobot_anydexrt.calibration import store


def _write(folder, text):
    (folder / "a.txt").write_text(text)
    store.write_meta(folder, {"teleop_id": "me", "glove": "sim"})


def test_folder_is_not_the_motor_calibration_json(tmp_path):
    folder = store.calibration_folder(tmp_path, "glove1")
    assert folder == tmp_path / "glove1.anydexrt"
    assert store.artifact_dir(folder, "specs/my_hand.yaml") == folder / "my_hand"
    assert store.calibration_folder(tmp_path, None).name == "default.anydexrt"
    with pytest.raises(store.CalibrationError, match="cannot name"):
        store.calibration_folder(tmp_path, "../evil")


def test_staged_folder_replaces_only_on_success(tmp_path):
    final = tmp_path / "me.anydexrt"
    with store.staged_folder(final) as staging:
        _write(staging, "old")
        assert not final.exists()
    assert (final / "a.txt").read_text() == "old"
    with pytest.raises(RuntimeError), store.staged_folder(final) as staging:
        _write(staging, "new")
        raise RuntimeError("training failed")
    assert (final / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["me.anydexrt"]
    with store.staged_folder(final) as staging:
        _write(staging, "new")
    assert (final / "a.txt").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["me.anydexrt"]


def test_keyboard_interrupt_keeps_previous(tmp_path):
    final = tmp_path / "me.anydexrt"
    with store.staged_folder(final) as staging:
        _write(staging, "old")
    with pytest.raises(KeyboardInterrupt), store.staged_folder(final) as staging:
        raise KeyboardInterrupt
    assert store.read_meta(final)["teleop_id"] == "me"


def test_recover_after_crash_between_renames(tmp_path):
    final = tmp_path / "me.anydexrt"
    with store.staged_folder(final) as staging:
        _write(staging, "old")
    final.rename(tmp_path / "me.anydexrt.previous")  # the crash window: old moved aside, new not yet in place
    (tmp_path / "me.anydexrt.partial").mkdir()
    assert store.read_meta(final)["glove"] == "sim"  # recovered on read
    assert (final / "a.txt").read_text() == "old"
    assert not (tmp_path / "me.anydexrt.partial").exists()


def test_read_meta_errors_are_sentences(tmp_path):
    with pytest.raises(store.CalibrationError, match="lerobot-calibrate"):
        store.read_meta(tmp_path / "none.anydexrt")
    folder = tmp_path / "bad.anydexrt"
    folder.mkdir()
    (folder / store.META_FILE).write_text("{not json")
    with pytest.raises(store.CalibrationError, match="damaged"):
        store.read_meta(folder)
    (folder / store.META_FILE).write_text(json.dumps({"format": store.FORMAT, "format_version": 99}))
    with pytest.raises(store.CalibrationError, match="version 99"):
        store.read_meta(folder)


def test_resolve_folder_takes_ids_and_paths(tmp_path):
    assert store.resolve_folder("glove1", tmp_path) == tmp_path / "glove1.anydexrt"
    assert store.resolve_folder(tmp_path / "x.anydexrt", "/elsewhere") == tmp_path / "x.anydexrt"
    with pytest.raises(store.CalibrationError, match=f"No calibration at {tmp_path / 'x.anydexrt'}"):
        store.read_meta(store.resolve_folder(tmp_path / "x.anydexrt"))
