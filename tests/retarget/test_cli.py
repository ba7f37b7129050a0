"""`anydexrt train / eval / retarget` end to end through `cli.main`, at tiny sizes: a few optimizer steps
on a small solver table, a short simulated recording. Quality is the benchmark's job, not these tests'."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lerobot_anydexrt.cli import main

HAND = "wuji"


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A recording and anchors of simulated operator 0, and an artifact trained on them in 4 steps."""
    root = tmp_path_factory.mktemp("cli")
    human, anchors, artifact = root / "op0.npz", root / "op0_anchors.npz", root / "artifact"
    assert main(["operator", "--n", "300", "--out", str(human), "--anchors", str(anchors)]) == 0
    code = main(
        [
            "train",
            "--hand",
            HAND,
            "--human",
            str(human),
            "--anchors",
            str(anchors),
            "--steps",
            "4",
            "--table-size",
            "4000",
            "--out",
            str(artifact),
        ]
    )
    assert code == 0
    return {"root": root, "human": human, "anchors": anchors, "artifact": artifact}


def test_train_writes_a_loadable_artifact_with_its_settings(workdir):
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.artifact import read_manifest

    manifest = read_manifest(workdir["artifact"])
    config = manifest["training"]["config"]
    assert manifest["hand"]["name"] == HAND
    assert (
        config["robot_table_size"] == 4000
        and config["epochs"] * config["points_per_epoch"] // config["batch_size"] == 4
    )
    assert len(manifest["training"]["losses_per_epoch"]) == config["epochs"]
    assert manifest["solver"]["table"]["n"] == 4000
    r = Retargeter.load(workdir["artifact"])
    assert r.retarget(np.zeros((5, 3)) + [0.0, 0.0, 0.15]).shape == (r.hand.dof,)


def test_train_without_anchors_warns_and_uses_the_simulated_operators(workdir, capsys):
    capsys.readouterr()
    out = workdir["root"] / "no_anchors"
    assert (
        main(
            [
                "train",
                "--hand",
                HAND,
                "--human",
                str(workdir["human"]),
                "--steps",
                "1",
                "--table-size",
                "4000",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    assert "warning: no --anchors given" in capsys.readouterr().err
    assert (out / "manifest.json").is_file()


def test_eval_json_prints_one_object_with_every_figure(workdir, capsys):
    capsys.readouterr()
    assert (
        main(["eval", "--artifact", str(workdir["artifact"]), "--human", str(workdir["human"]), "--n", "20", "--json"])
        == 0
    )
    out = capsys.readouterr().out.strip()
    result = json.loads(out)  # exactly one JSON document: anything else on stdout fails to parse
    assert {"gmc", "lmc", "mapper", "per_finger", "coverage", "pinch", "latency_us"} <= set(result)
    assert set(result["mapper"]) == {"gmc", "lmc"}
    assert set(result["per_finger"]) == {"thumb", "index", "middle", "ring", "pinky"}
    for value in (result["gmc"], result["lmc"], result["mapper"]["gmc"], result["mapper"]["lmc"]):
        assert -100.0 <= value <= 100.0
    assert 0.0 <= result["coverage"] <= 1.0
    assert result["pinch"]["selected_by"] == "true"  # the simulated glove's recording knows the true tips
    assert result["latency_us"]["median"] > 0 and result["latency_us"]["n"] == 20


@pytest.mark.parametrize("degrees", [0.0, 90.0])
def test_retarget_writes_the_stateful_runtime_output(workdir, degrees):
    from lerobot_anydexrt.human.data import load_human, rotate_y
    from lerobot_anydexrt.retarget import Retargeter

    out = workdir["root"] / f"q_{degrees:.0f}.npz"
    args = ["retarget", "--artifact", str(workdir["artifact"]), "--human", str(workdir["human"]), "--out", str(out)]
    assert main([*args, "--rotate-y", str(degrees)]) == 0
    human = rotate_y(load_human(workdir["human"]), degrees)
    r = Retargeter.load(workdir["artifact"])
    expected = np.stack([r.retarget(frame) for frame in human.fingertips])
    with np.load(out) as written:
        np.testing.assert_array_equal(written["q"], expected)
        assert written["joint_names"].tolist() == r.joint_names
        np.testing.assert_allclose(written["tips"], r.hand.fingertips(expected), atol=1e-9)


def test_rotating_the_input_changes_the_commands(workdir):
    with np.load(workdir["root"] / "q_0.npz") as a, np.load(workdir["root"] / "q_90.npz") as b:
        assert not np.allclose(a["q"], b["q"])


def test_cuda_without_a_gpu_is_a_clear_error(workdir, capsys):
    import torch

    if torch.cuda.is_available():
        pytest.skip("a CUDA GPU is present")
    capsys.readouterr()
    code = main(
        [
            "train",
            "--hand",
            HAND,
            "--human",
            str(workdir["human"]),
            "--device",
            "cuda",
            "--out",
            str(workdir["root"] / "gpu"),
        ]
    )
    err = capsys.readouterr().err
    assert code == 2 and "no CUDA GPU" in err and err.count("\n") == 1
    assert not (workdir["root"] / "gpu").exists()


@pytest.mark.parametrize(
    "command",
    [
        ["train", "--hand", HAND, "--human", "{root}/missing.npz", "--out", "{root}/never"],
        ["train", "--hand", HAND, "--human", "{human}", "--anchors", "{root}/missing.npz", "--out", "{root}/never"],
        ["eval", "--artifact", "{root}/no_artifact", "--human", "{human}", "--json"],
        ["retarget", "--artifact", "{artifact}", "--human", "{root}/missing.npz", "--out", "{root}/q.npz"],
    ],
)
def test_a_missing_file_is_one_line_and_exit_2(workdir, capsys, command):
    argv = [part.format(**{k: str(v) for k, v in workdir.items()}) for part in command]
    capsys.readouterr()
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2
    assert captured.err.startswith("error: ") and captured.err.count("\n") == 1
    assert "Traceback" not in captured.err and captured.out == ""
    assert not (workdir["root"] / "never").exists()
