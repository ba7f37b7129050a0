"""Test settings: hand assets from ../shared/hands, caches and LeRobot calibration in a temp dir.

LeRobot reads HF_LEROBOT_* at import time, so they are set here before any test imports it.
"""

import os
import tempfile
from pathlib import Path

_ROOT = Path(__file__).resolve().parents[1]
SHARED = _ROOT.parent / "shared"
_TMP = Path(tempfile.mkdtemp(prefix="anydexrt-tests-"))

os.environ.setdefault("ANYDEXRT_HAND_DIR", str(SHARED / "hands"))
os.environ.setdefault("ANYDEXRT_CACHE_DIR", str(_TMP / "cache"))
os.environ.setdefault("HF_LEROBOT_HOME", str(_TMP / "lerobot"))
os.environ.setdefault("HF_LEROBOT_CALIBRATION", str(_TMP / "lerobot" / "calibration"))
os.environ.setdefault("HF_HUB_OFFLINE", "1")
# torch/OpenMP spin-waiting makes small calls 3-10x slower on shared cores.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _fresh_device_sides(monkeypatch):
    """Each test starts with no teleoperator or robot side claimed (`sides.claim`) and no robot config
    remembered for the teleoperator config's hand and side checks (a config an earlier test still holds)."""
    from lerobot_anydexrt import sides
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import config_anydexrt_flexiv_wuji

    sides._devices.clear()
    monkeypatch.setattr(config_anydexrt_flexiv_wuji, "_latest_config", None)
    yield
