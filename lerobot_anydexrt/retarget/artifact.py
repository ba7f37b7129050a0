"""Trained retargeter artifacts: a directory with `weights.safetensors` and `manifest.json`.

Why this format: safetensors holds only named arrays and JSON only data, so loading an artifact never
executes code from it (no pickle). The manifest records everything needed to rebuild the runtime and to
know what it is: the hand (spec and URDF hash), normalisation statistics, which sample table the solver
searches (sampler, n, seed, cache key: the table is rebuilt from the hand, not stored), training
settings, seed, package versions, losses per epoch, and the SHA-256 of the weights file so a damaged
file is caught even where safetensors would still parse it.

Every way an artifact can be unusable (missing file, truncated or damaged weights, malformed or
unknown-version manifest, another hand) raises one `ArtifactError` sentence.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.errors import ArtifactError, SideError
from lerobot_anydexrt.versioned_json import read_versioned_json

FORMAT = "anydexrt-retargeter"
FORMAT_VERSION = 1
WEIGHTS_FILE = "weights.safetensors"
MANIFEST_FILE = "manifest.json"
_REQUIRED_KEYS = ("format", "format_version", "hand", "normalization", "solver", "weights_sha256")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def save_artifact(directory: str | Path, tensors: dict[str, np.ndarray], manifest: dict[str, Any]) -> Path:
    """Write `tensors` and `manifest` (format fields and weights hash added) into `directory`."""
    from safetensors.numpy import save_file

    out = Path(directory)
    try:
        out.mkdir(parents=True, exist_ok=True)
        weights = out / WEIGHTS_FILE
        save_file({k: np.ascontiguousarray(v) for k, v in tensors.items()}, str(weights))
        full = {"format": FORMAT, "format_version": FORMAT_VERSION, **manifest, "weights_sha256": _sha256(weights)}
        (out / MANIFEST_FILE).write_text(json.dumps(full, indent=2, sort_keys=True))
    except OSError as exc:
        raise ArtifactError(f"Cannot write the artifact to {out}: {exc.strerror or exc}.") from None
    return out


def read_manifest(directory: str | Path) -> dict[str, Any]:
    """The validated manifest of an artifact directory."""
    root = Path(directory)
    path = root / MANIFEST_FILE
    if not root.is_dir():
        raise ArtifactError(f"No artifact directory at {root}; train one with `anydexrt train --out {root}`.")
    if not path.is_file():
        raise ArtifactError(f"{path} is missing; the artifact is incomplete, re-run `anydexrt train`.")
    remedy = "re-train the retargeter with `anydexrt train` (or use the package version that wrote it)"
    manifest = read_versioned_json(path, FORMAT, FORMAT_VERSION, "retargeter manifest", remedy, ArtifactError)
    missing = [k for k in _REQUIRED_KEYS if k not in manifest]
    if missing:
        raise ArtifactError(f"{path} lacks {', '.join(missing)}; the manifest is damaged, re-run `anydexrt train`.")
    return manifest


def load_artifact(directory: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """(tensors, manifest) of an artifact directory, after every integrity check."""
    from safetensors import SafetensorError
    from safetensors.numpy import load_file

    manifest = read_manifest(directory)
    weights = Path(directory) / WEIGHTS_FILE
    if not weights.is_file():
        raise ArtifactError(f"{weights} is missing; the artifact is incomplete, re-run `anydexrt train`.")
    if _sha256(weights) != manifest["weights_sha256"]:
        raise ArtifactError(f"{weights} does not match its manifest (damaged or truncated); re-run `anydexrt train`.")
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as exc:
        raise ArtifactError(f"{weights} cannot be read ({exc}); re-run `anydexrt train`.") from None
    return tensors, manifest


def check_hand(manifest: dict[str, Any], name: str, urdf_hash: str, directory: str | Path) -> None:
    """Refuse an artifact trained for another hand or another version of its URDF."""
    want = manifest["hand"]
    if want.get("name") != name or want.get("urdf_hash") != urdf_hash:
        raise ArtifactError(
            f"The artifact {directory} was trained for hand {want.get('name')!r} (URDF hash "
            f"{str(want.get('urdf_hash'))[:12]}), not for {name!r} (URDF hash {urdf_hash[:12]}); "
            "train one for this hand."
        )


def manifest_side(manifest: dict[str, Any]) -> str:
    """The hand side an artifact was trained for (artifacts from before sides were recorded are right-handed)."""
    return str(manifest["hand"].get("side", "right"))


def check_side(manifest: dict[str, Any], side: str, directory: str | Path) -> None:
    """Refuse an artifact trained for the other hand (a left retargeter on a right hand, or back)."""
    if manifest_side(manifest) != side:
        raise SideError(
            f"The artifact {directory} was trained for a {manifest_side(manifest)} hand, not a {side} one; "
            f"train one for the {side} hand or set the side to {manifest_side(manifest)}."
        )


def require(tensors: dict[str, np.ndarray], keys: list[str], directory: str | Path) -> None:
    """Every named array must be present."""
    missing = [k for k in keys if k not in tensors]
    if missing:
        raise ArtifactError(
            f"{Path(directory) / WEIGHTS_FILE} lacks {missing[0]}; the artifact is damaged, re-run `anydexrt train`."
        )


# Pinch templates may sit this far outside the joint limits (float rounding of a table sample), radians.
_LIMIT_TOLERANCE = 1e-4


def check_values(tensors: dict[str, np.ndarray], lower: np.ndarray, upper: np.ndarray, directory: str | Path) -> None:
    """Refuse weights that are not finite and pinch templates outside the hand's joint limits: a tampered or
    damaged artifact whose hash was recomputed would otherwise turn every frame into garbage commands."""
    weights = Path(directory) / WEIGHTS_FILE
    for key, value in tensors.items():
        if np.issubdtype(value.dtype, np.floating) and not np.isfinite(value).all():
            raise ArtifactError(f"{weights} holds non-finite values in {key}; the artifact is damaged, re-train it.")
    for key in (k for k in tensors if k.startswith("pinch.") and k.endswith(".q")):
        q, joints = tensors[key], np.asarray(tensors[key[: -len(".q")] + ".joints"], dtype=int)
        lo, hi = np.asarray(lower)[joints] - _LIMIT_TOLERANCE, np.asarray(upper)[joints] + _LIMIT_TOLERANCE
        if q.size and (np.any(q < lo) or np.any(q > hi)):
            raise ArtifactError(
                f"{weights} holds pinch templates ({key}) outside the hand's joint limits; "
                "the artifact is damaged or tampered with, re-train it."
            )
