"""LeRobot's own console scripts find `--teleop.type=anydexrt_manus` through plugin discovery alone."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent


def _script(name):
    path = BIN / name
    if not path.exists():
        path = shutil.which(name)
    if path is None:
        pytest.skip(f"{name} is not installed")
    return str(path)


def _help(*args):
    out = subprocess.run(
        [*args, "--help"], capture_output=True, text=True, timeout=240, env=os.environ.copy(), stdin=subprocess.DEVNULL
    )
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout


def test_lerobot_record_lists_the_teleoperator_type():
    text = _help(_script("lerobot-record"))
    assert "anydexrt_manus" in text.split("--teleop.type", 1)[1].split("}", 1)[0]


def test_lerobot_teleoperate_shows_the_teleoperator_settings():
    text = _help(_script("lerobot-teleoperate"), "--teleop.type=anydexrt_manus")
    for flag in (
        "--teleop.glove",
        "--teleop.tracker",
        "--teleop.live_port",
        "--teleop.safety.max_joint_vel",
        "--teleop.mounting.tracker_to_wrist_rpy_deg",
        "--teleop.artifact",
    ):
        assert flag in text, flag
