"""`anydexrt operator` writes files the loaders read, documents its options and reports bad input."""

import numpy as np

from lerobot_anydexrt.cli import build_parser, main
from lerobot_anydexrt.human.anchors import load_anchors
from lerobot_anydexrt.human.data import load_human


def test_operator_writes_loadable_human_data_and_anchors(tmp_path, capsys):
    out, anchors = tmp_path / "op.npz", tmp_path / "anchors.npz"
    rc = main(
        ["operator", "--out", str(out), "--n", "400", "--seed", "2", "--operator", "3", "--anchors", str(anchors)]
    )
    assert rc == 0
    data = load_human(out)
    assert (
        data.fingertips.shape == (400, 5, 3)
        and data.keypoints.shape == (400, 21, 3)
        and data.frames.shape == (400, 5, 3, 3)
    )
    assert data.meta["operator"] == 3 and data.meta["glove"] == "manus"
    assert np.linalg.norm(data.keypoints - data.keypoints[:, :1], axis=-1).max() < 0.3  # metres
    assert load_anchors(anchors).hand_tips["bending"].shape == (5, 5, 5, 3)
    assert "wrote 400 samples of operator 3" in capsys.readouterr().out


def test_help_documents_every_option():
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command").choices["operator"]
    text = sub.format_help()
    for action in sub._actions:
        assert action.help, action.dest
        assert all(opt in text for opt in action.option_strings)


def test_bad_input_is_one_line_without_traceback(tmp_path, capsys):
    assert main(["operator", "--out", str(tmp_path / "op.csv"), "--n", "10"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --out") and "Traceback" not in err and err.count("\n") == 1


def test_a_left_handed_operator_is_the_mirror_image_and_train_takes_it_back(tmp_path):
    from lerobot_anydexrt.cli._common import load_human_rotated
    from lerobot_anydexrt.sides import data_side

    files = {}
    for side in ("right", "left"):
        files[side] = tmp_path / f"{side}.npz", tmp_path / f"{side}_anchors.npz"
        argv = ["operator", "--out", str(files[side][0]), "--n", "60", "--side", side, "--anchors", str(files[side][1])]
        assert main(argv) == 0
    right, left = load_human(files["right"][0]), load_human(files["left"][0])
    assert data_side(left) == "left" and data_side(right) == "right"
    np.testing.assert_allclose(left.fingertips, right.fingertips * [1, -1, 1], atol=1e-7)
    assert load_anchors(files["left"][1]).meta["side"] == "left"
    back = load_human_rotated(str(files["left"][0]), 0.0)  # what train / eval / retarget read
    np.testing.assert_allclose(back.fingertips, right.fingertips, atol=1e-7)
    np.testing.assert_allclose(back.frames, right.frames, atol=1e-4)
