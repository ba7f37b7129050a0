"""Where the package finds hand assets and keeps its caches (settings, overridable by environment)."""

from __future__ import annotations

import os
from pathlib import Path

HAND_DIR_ENV = "ANYDEXRT_HAND_DIR"
CACHE_DIR_ENV = "ANYDEXRT_CACHE_DIR"

# Set by `set_hand_asset_dir` (e.g. from a CLI option); takes precedence over the environment.
_hand_dir_override: Path | None = None


def hand_asset_dir() -> Path | None:
    """Directory holding `<hand>/<hand>_right_kinematics.urdf` for the built-in hand specs."""
    if _hand_dir_override is not None:
        return _hand_dir_override
    value = os.environ.get(HAND_DIR_ENV)
    return Path(value).expanduser() if value else None


def set_hand_asset_dir(path: str | Path | None) -> None:
    """Use `path` as the hand-asset directory for this process (None: back to `ANYDEXRT_HAND_DIR`)."""
    global _hand_dir_override
    _hand_dir_override = Path(path).expanduser() if path is not None else None


def cache_dir() -> Path:
    """Directory for sample tables and other derived data (safe to delete)."""
    value = os.environ.get(CACHE_DIR_ENV)
    base = (
        Path(value).expanduser()
        if value
        else Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "anydexrt"
    )
    base.mkdir(parents=True, exist_ok=True)
    return base
