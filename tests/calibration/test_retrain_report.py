"""Re-training from a stored calibration (another hand, no capture), the report, and their CLI hooks."""

import json
import shutil

import numpy as np
import pytest

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.cli import main


def test_report_files_and_warnings(calibrated):
    _, folder = calibrated
    page = folder / "report" / "wuji" / "report.md"
    text = page.read_text()
    for section in (
        "## Warnings",
        "## Fingertip clouds",
        "## Anchors",
        "## Contact classifier",
        "## Motion consistency",
        "## Pinches",
    ):
        assert section in text
    for figure in ("clouds.png", "anchors.png", "contact_roc.png"):
        assert (page.parent / figure).stat().st_size > 10_000
        assert f"]({figure})" in text
    data = json.loads((page.parent / "report.json").read_text())
    assert set(data["anchor_residual_mm"]) == {"thumb", "index", "middle", "ring", "pinky"}
    assert set(data["roc_auc"]) == {"thumb-index", "thumb-middle", "thumb-ring", "thumb-pinky"}
    assert -100 <= data["motion"]["end_to_end"]["lmc"] <= 100
    pinch = data["pinch"]["on"]["thumb-index"]
    assert pinch["n"] > 0 and 0 <= pinch["success"] <= 1 and pinch["median_gap_mm"] >= 0
    assert set(data["pinch"]) == {"on", "off"} and "false_closure" in data["pinch"]["off"]
    # The tiny test calibration deserves its warnings: few samples, a collapsed map.
    assert any("exploration samples (recommended 300)" in w for w in data["warnings"])
    assert any("collapsed map" in w for w in data["warnings"])


def test_report_cli_regenerates(calibrated, capsys):
    _, folder = calibrated
    shutil.rmtree(folder / "report" / "wuji")
    assert main(["report", str(folder), "--hand", "wuji"]) == 0
    assert (folder / "report" / "wuji" / "report.md").is_file()
    assert str(folder / "report" / "wuji" / "report.md") in capsys.readouterr().out
    assert main(["report", str(folder), "--hand", "shadow"]) == 2
    assert "no retargeter for 'shadow'" in capsys.readouterr().err


def test_frame_check_flags_a_rotated_glove():
    from scipy.spatial.transform import Rotation

    from lerobot_anydexrt.calibration.report import ROTATION_WARN_DEG, frame_check
    from lerobot_anydexrt.human.skeleton import HandSkeleton

    sk = HandSkeleton.from_anthropometry()
    kp = sk.forward(np.zeros((4, 5, 4)))
    assert max(frame_check(kp).values()) < ROTATION_WARN_DEG
    rotated = kp @ Rotation.from_euler("y", 60, degrees=True).as_matrix().T
    assert frame_check(rotated)["palm_normal_vs_x"] > ROTATION_WARN_DEG


def test_roc_curve():
    from lerobot_anydexrt.calibration.report import roc_curve

    _, _, auc = roc_curve(np.array([0.9, 0.8, 0.3, 0.1]), np.array([1, 1, 0, 0]))
    assert auc == pytest.approx(1.0)
    _, _, auc = roc_curve(np.array([0.1, 0.2, 0.8, 0.9]), np.array([1, 1, 0, 0]))
    assert auc == pytest.approx(0.0)


def test_retrain_for_another_hand_without_capture(calibrated, allegro_artifact):
    from lerobot_anydexrt.retarget import Retargeter

    _, folder = calibrated
    assert allegro_artifact == store.artifact_dir(folder, "allegro")
    retargeter = Retargeter.load(allegro_artifact)
    assert retargeter.hand.name == "allegro" and len(retargeter.hand.fingers) == 4
    assert (folder / "report" / "allegro" / "report.md").is_file()
    assert (folder / "wuji" / "manifest.json").is_file()  # the calibrated hand's artifact is kept


def test_anchor_set_that_cannot_place_a_finger_is_refused(calibrated):
    import dataclasses

    from lerobot_anydexrt.calibration.captures import load_captures
    from lerobot_anydexrt.calibration.retrain import train_from_captures
    from lerobot_anydexrt.calibration.settings import CalibrationSettings
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.human.anchors import AnchorSet

    _, folder = calibrated
    captures = load_captures(folder)
    tips = {k: v.copy() for k, v in captures.anchors.hand_tips.items()}
    tips["bending"][2] = tips["bending"][2][:1]  # every middle-finger bending pose at the same place
    frozen = AnchorSet(tips, captures.anchors.t, captures.anchors.meta)
    with pytest.raises(store.CalibrationError, match="middle's bending anchor poses span only 0.0 mm"):
        train_from_captures(load_hand("wuji"), dataclasses.replace(captures, anchors=frozen), CalibrationSettings())


def test_train_cli_from_calibration_errors(capsys):
    assert main(["train", "--hand", "wuji", "--from-calibration", "nobody"]) == 2
    assert "No calibration at" in capsys.readouterr().err
