"""lerobot-anydexrt: calibration-free dexterous-hand retargeting (AnyDexRT) for LeRobot teleoperation.

Public API (lazy, so importing the package stays cheap):
- `load_hand(name_or_spec_path)` -> `HandModel`
- `load_human(path)` -> `HumanData`
- `Retargeter.load(dir)` -> runtime retargeter
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from lerobot_anydexrt.frames import FINGERS

__version__ = "0.1.0"

_LAZY = {
    "load_hand": "lerobot_anydexrt.hands",
    "HandModel": "lerobot_anydexrt.hands",
    "load_human": "lerobot_anydexrt.human.data",
    "HumanData": "lerobot_anydexrt.human.data",
    "Retargeter": "lerobot_anydexrt.retarget",
}

__all__ = ["FINGERS", "__version__", *_LAZY]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'lerobot_anydexrt' has no attribute {name!r}")
