"""LeRobot's own console script finds the robot through plugin discovery (no flags, no patching)."""

import os
import subprocess
import sys
from pathlib import Path


def test_lerobot_calibrate_finds_and_runs_the_robot(tmp_path):
    script = Path(sys.executable).with_name("lerobot-calibrate")
    result = subprocess.run(
        [str(script), "--robot.type=anydexrt_flexiv_wuji", "--robot.id=cli", f"--robot.calibration_dir={tmp_path}"],
        stdin=subprocess.DEVNULL,
        capture_output=True,
        text=True,
        timeout=300,
        env=os.environ.copy(),
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "AnyDexRTFlexivWuji" in result.stdout + result.stderr
