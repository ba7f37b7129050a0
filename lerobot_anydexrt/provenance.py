"""Which version of the package's method code produced a number or an artifact.

A hash of the source that computes retargeting results (hand models, human data, metrics, the method,
the baselines and the benchmark), so caches of benchmark results and of the teleoperator's default
retargeter are never reused after that code changes. The LeRobot devices, the CLI and the docs are
left out: changing them changes no result.
"""

from __future__ import annotations

import hashlib
from functools import cache
from pathlib import Path

# The parts of the package whose code decides a benchmark number (not the LeRobot devices or the CLI).
_RESULT_CODE = ("frames.py", "hands", "human", "metrics", "retarget", "baselines", "bench")


@cache
def code_fingerprint() -> str:
    """12 hex digits over the source of the package parts that compute benchmark results."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for part in _RESULT_CODE:
        files = [root / part] if part.endswith(".py") else sorted((root / part).rglob("*"))
        for path in files:
            if path.is_file() and path.suffix in (".py", ".yaml"):
                digest.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()[:12]
