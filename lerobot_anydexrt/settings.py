"""Where the package finds hand assets and keeps its caches (settings, overridable by environment)."""

from __future__ import annotations

import os
from pathlib import Path

HAND_DIR_ENV = "ANYDEXRT_HAND_DIR"
CACHE_DIR_ENV = "ANYDEXRT_CACHE_DIR"
# Kinematics-only URDFs of the hands whose licences allow redistribution, shipped as package data.
PACKAGED_HAND_DIR = Path(__file__).parent / "hands" / "assets"

# Set by `set_hand_asset_dir` (e.g. from a CLI option); takes precedence over the environment.
_hand_dir_override: Path | None = None


def hand_asset_dir() -> Path | None:
    """Directory holding `<hand>/<hand>_right_kinematics.urdf` for the built-in hand specs."""
    if _hand_dir_override is not None:
        return _hand_dir_override
    value = os.environ.get(HAND_DIR_ENV)
    return Path(value).expanduser() if value else None


def resolve_hand_asset(relative: str | Path) -> Path:
    """`relative` (e.g. `wuji/wuji_right_kinematics.urdf`) in the hand-asset directory, else the packaged copy.

    A file missing from both resolves to the hand-asset directory's path (or the packaged one when none is
    set), so the caller's error names where it was looked for.
    """
    user_dir = hand_asset_dir()
    if user_dir is not None and (user_dir / relative).is_file():
        return (user_dir / relative).resolve()  # a relative setting means the cwd
    if (PACKAGED_HAND_DIR / relative).is_file():
        return PACKAGED_HAND_DIR / relative
    return ((user_dir or PACKAGED_HAND_DIR) / relative).resolve()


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
