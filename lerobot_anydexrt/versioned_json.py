"""Read a versioned JSON file of this package (artifact manifest, calibration metadata) safely.

Plain JSON, never pickle: reading executes nothing from the file. Each failure is one sentence naming
the file and what to do.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from lerobot_anydexrt.errors import AnyDexRTError


def read_versioned_json(
    path: Path, fmt: str, version: int, what: str, remedy: str, error: type[AnyDexRTError] = AnyDexRTError
) -> dict[str, Any]:
    """The JSON object in `path` whose `format` is `fmt` and `format_version` is `version`, else `error`."""
    try:
        data = json.loads(path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise error(f"{path} is not valid JSON (damaged or truncated); {remedy}.") from None
    if not isinstance(data, dict) or data.get("format") != fmt:
        raise error(f"{path} is not an AnyDexRT {what}.")
    if data.get("format_version") != version:
        raise error(
            f"{path} has format version {data.get('format_version')!r}; this package reads version {version}, so "
            f"{remedy}."
        )
    return data
