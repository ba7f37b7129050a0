"""Where the package finds hand assets and keeps its caches (settings, overridable by environment)."""

from __future__ import annotations

import os
from pathlib import Path

HAND_DIR_ENV = "ANYDEXRT_HAND_DIR"
CACHE_DIR_ENV = "ANYDEXRT_CACHE_DIR"


def hand_asset_dir() -> Path | None:
    """Directory holding `<hand>/<hand>_right_kinematics.urdf` for the built-in hand specs."""
    value = os.environ.get(HAND_DIR_ENV)
    return Path(value).expanduser() if value else None


def cache_dir() -> Path:
    """Directory for sample tables and other derived data (safe to delete)."""
    value = os.environ.get(CACHE_DIR_ENV)
    base = Path(value).expanduser() if value else Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "anydexrt"
    base.mkdir(parents=True, exist_ok=True)
    return base
