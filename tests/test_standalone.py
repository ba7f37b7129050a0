"""The installed package alone: no hand-asset directory, run from a folder outside the repository."""

import os
import subprocess
import sys
from pathlib import Path

BIN = Path(sys.executable).parent


def _run(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("ANYDEXRT_HAND_DIR", "PYTHONSAFEPATH")}
    return subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=600)


def test_hands_check_and_train_wuji_outside_the_repository_without_a_hand_dir(tmp_path):
    anydexrt = str(BIN / "anydexrt")
    check = _run([anydexrt, "hands", "check", "wuji"], tmp_path)
    assert check.returncode == 0, check.stdout + check.stderr
    assert "lerobot_anydexrt/hands/assets/wuji/wuji_right_kinematics.urdf" in check.stdout
    operator = _run([anydexrt, "operator", "--out", "human.npz", "--n", "2000"], tmp_path)
    assert operator.returncode == 0, operator.stderr
    train = _run(
        [
            anydexrt,
            "train",
            "--hand",
            "wuji",
            "--human",
            "human.npz",
            "--steps",
            "4",
            "--table-size",
            "2000",
            "--out",
            "artifact",
        ],
        tmp_path,
    )
    assert train.returncode == 0, train.stderr
    assert (tmp_path / "artifact" / "manifest.json").is_file()
    inspire = _run([anydexrt, "hands", "check", "inspire"], tmp_path)
    assert inspire.returncode == 2 and "Traceback" not in inspire.stderr
    assert "not shipped with the package" in inspire.stderr and "github.com/dexsuite/dex-urdf" in inspire.stderr
