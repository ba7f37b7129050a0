"""Which version of the package's method code produced a number or an artifact.

A hash of the source that computes retargeting results (hand models, human data, metrics, the method,
the baselines and the benchmark), so caches of benchmark results and of the teleoperator's default
retargeter are never reused after that code changes. The LeRobot devices, the CLI, the docs and the
benchmark's presentation (its page, figures, summary arithmetic and cache files, all rebuilt from cached
results) are left out: changing them changes no result, and a study that takes hours keeps its cache.
Python files are hashed as their syntax tree without docstrings, so comments, docstrings and layout
are left out too.
"""

from __future__ import annotations

import ast
import hashlib
from functools import cache
from pathlib import Path

# The parts of the package whose code decides a benchmark number (not the LeRobot devices or the CLI).
_RESULT_CODE = ("frames.py", "hands", "human", "metrics", "retarget", "baselines", "bench")
_PRESENTATION = (
    "bench/report.py",
    "bench/figures.py",
    "bench/summary.py",
    "bench/study.py",
    "bench/cache.py",
    "bench/geort_page.py",
    "bench/retargeter_page.py",
    "bench/hyperparameters.py",
)


def _code(path: Path) -> bytes:
    """What of a source file decides results: a .py file's syntax tree without docstrings, other files as is."""
    if path.suffix != ".py":
        return path.read_bytes()
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and body:
            first = body[0]
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                node.body = body[1:] or [ast.Pass()]
    return ast.dump(tree).encode()


@cache
def code_fingerprint() -> str:
    """12 hex digits over the code of the package parts that compute benchmark results."""
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for part in _RESULT_CODE:
        files = [root / part] if part.endswith(".py") else sorted((root / part).rglob("*"))
        for path in files:
            name = path.relative_to(root).as_posix()
            if path.is_file() and path.suffix in (".py", ".yaml") and name not in _PRESENTATION:
                digest.update(name.encode() + b"\0" + _code(path))
    return digest.hexdigest()[:12]
