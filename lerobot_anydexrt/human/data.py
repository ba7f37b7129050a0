"""Human fingertip data: the one in-memory form every consumer reads, its loaders and its writer.

`HumanData` holds fingertips (N, 5, 3) and their local frames (N, 5, 3, 3) in metres, in the operator
wrist frame of `lerobot_anydexrt.frames`, plus the 21 MediaPipe keypoints when known. `load_human` reads
this project's `.npz`, a plain `(N, 21, 3)` `.npy` keypoint array (GeoRT's format) and MediaPipe
recordings (an `.npz` with `keypoints` only); frames and fingertips missing from a file are built from
its keypoints. Files are user input: anything wrong with one raises `HumanDataError` naming the file and
the array.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.frames import MEDIAPIPE_TIPS, frames_from_keypoints

ARRAY_KEYS: tuple[str, ...] = ("fingertips", "frames", "keypoints", "labels", "timestamps", "true_fingertips")
KNOWN_KEYS: tuple[str, ...] = (*ARRAY_KEYS, "meta")
PINCH_PAIRS: tuple[str, ...] = ("thumb-index", "thumb-middle", "thumb-ring", "thumb-pinky")

# A whole hand fits in this radius around the wrist; data spanning far more is not in metres.
_MAX_HAND_RADIUS_M = 0.5
# The wrist keypoint of wrist-frame data sits at the origin (tolerance for tracker noise).
_MAX_WRIST_OFFSET_M = 0.02
_ORTHONORMAL_TOL = 1e-3
_SHAPES: dict[str, tuple[int, ...]] = {
    "fingertips": (5, 3),
    "frames": (5, 3, 3),
    "keypoints": (21, 3),
    "labels": (len(PINCH_PAIRS),),
    "timestamps": (),
    "true_fingertips": (5, 3),
}


@dataclass(frozen=True, eq=False)
class HumanData:
    """Human hand samples in the operator wrist frame, metres.

    - `fingertips (N, 5, 3)`, `frames (N, 5, 3, 3)` (columns e1 distal, e2, e3 palmar), float32;
    - `keypoints (N, 21, 3) | None`: MediaPipe order, when the source has them;
    - `labels (N, 4) | None`: true thumb-finger contact per `PINCH_PAIRS` (for the contact classifier);
    - `timestamps (N,) | None`: seconds, non-decreasing, for recordings;
    - `true_fingertips (N, 5, 3) | None`: what the hand really did, when the data are a simulated glove's
      measurement (evaluation only);
    - `meta`: JSON-serialisable facts about the source (operator, glove preset, seed...); `meta["source"]`
      names the file it was loaded from and is not written back.
    """

    fingertips: np.ndarray
    frames: np.ndarray
    keypoints: np.ndarray | None = None
    labels: np.ndarray | None = None
    timestamps: np.ndarray | None = None
    true_fingertips: np.ndarray | None = None
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        arrays = _validated(self.arrays(), self.meta.get("source", "the human data"))
        for key, value in arrays.items():
            object.__setattr__(self, key, value)

    @classmethod
    def from_keypoints(cls, keypoints: np.ndarray, **fields: Any) -> HumanData:
        """Fingertips and frames built from MediaPipe keypoints (N, 21, 3), by the shared frame rule."""
        keypoints = np.asarray(keypoints, dtype=np.float64)
        return cls(
            fingertips=keypoints[:, MEDIAPIPE_TIPS],
            frames=frames_from_keypoints(keypoints),
            keypoints=keypoints,
            **fields,
        )

    def __len__(self) -> int:
        return len(self.fingertips)

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays present, by `ARRAY_KEYS` name."""
        return {k: getattr(self, k) for k in ARRAY_KEYS if getattr(self, k) is not None}

    def select(self, index: Any) -> HumanData:
        """The samples at `index` (slice, integer array or boolean mask), e.g. for a train/test split."""
        arrays = {k: v[index] for k, v in self.arrays().items()}
        return dataclasses.replace(self, **arrays)


def _validated(arrays: dict[str, np.ndarray], source: str) -> dict[str, np.ndarray]:
    """The arrays cast to their dtypes, or a `HumanDataError` naming `source` and the faulty array."""
    n = None
    out = {}
    for key, value in arrays.items():
        value = np.asarray(value)
        if value.dtype.kind not in "biuf":
            raise HumanDataError(f"`{key}` in {source} has dtype {value.dtype}; store it as numbers.")
        if value.shape[1:] != _SHAPES[key] or value.ndim != len(_SHAPES[key]) + 1:
            want = ", ".join(["N", *map(str, _SHAPES[key])])
            raise HumanDataError(f"`{key}` in {source} has shape {value.shape}; it must be ({want}).")
        if n is None:
            n = len(value)
        if len(value) != n:
            raise HumanDataError(f"`{key}` in {source} has {len(value)} rows but the other arrays have {n}.")
        if not np.isfinite(value).all():
            bad = int((~np.isfinite(value.reshape(len(value), -1))).any(axis=1).sum())
            raise HumanDataError(
                f"`{key}` in {source} has NaN or infinite values in {bad} rows; drop or fill those rows."
            )
        out[key] = value
    if n == 0:
        raise HumanDataError(f"{source} holds no samples (its arrays have 0 rows).")
    for key in ("fingertips", "keypoints", "true_fingertips"):
        if key in out:
            _check_metres(out[key], key, source)
    if "keypoints" in out:
        offset = float(np.median(np.linalg.norm(out["keypoints"][:, 0], axis=-1)))
        if offset > _MAX_WRIST_OFFSET_M:
            raise HumanDataError(
                f"`keypoints` in {source} are not in the wrist frame (the wrist, keypoint 0, sits {offset:.3f} m "
                "from the origin); subtract the wrist position and rotate into the wrist frame first."
            )
    if "frames" in out:
        frames = out["frames"].astype(np.float64)
        error = np.abs(np.swapaxes(frames, -1, -2) @ frames - np.eye(3)).max()
        if error > _ORTHONORMAL_TOL:
            raise HumanDataError(f"`frames` in {source} are not rotation matrices (|RᵀR - I| up to {error:.3g}).")
    if "labels" in out and not np.isin(out["labels"], (0, 1)).all():
        raise HumanDataError(f"`labels` in {source} must be 0 or 1 (thumb-finger contact per pair).")
    if "timestamps" in out and (np.diff(out["timestamps"]) < 0).any():
        raise HumanDataError(f"`timestamps` in {source} go backwards; sort the samples by time.")
    casts = {"labels": bool, "timestamps": np.float64}
    return {k: v.astype(casts.get(k, np.float32)) for k, v in out.items()}


def _check_metres(points: np.ndarray, key: str, source: str) -> None:
    """Hands reach ~0.2 m from the wrist; far larger extents are millimetres or centimetres."""
    wrist = points[:, :1] if key == "keypoints" else 0.0  # keypoints may still be off the origin
    radius = float(np.median(np.linalg.norm(points - wrist, axis=-1).max(axis=-1)))
    if radius > _MAX_HAND_RADIUS_M:
        unit = (
            "millimetres (divide by 1000)"
            if radius > 50
            else "centimetres (divide by 100)"
            if radius > 5
            else "some unit other than metres"
        )
        raise HumanDataError(
            f"`{key}` in {source} reach {radius:.3g} from the wrist where a hand reaches about 0.2 m, so they look "
            f"like {unit}; convert them to metres and save again."
        )


def load_human(path: str | Path) -> HumanData:
    """Human data from this project's `.npz`, a `(N, 21, 3)` `.npy` keypoint array, or a MediaPipe `.npz`."""
    path = Path(path)
    arrays, meta = read_npz(path, KNOWN_KEYS, "human data")
    if NPY_ARRAY in arrays:
        arrays = {"keypoints": arrays.pop(NPY_ARRAY)}
    meta = {**meta, "source": str(path)}
    if "frames" not in arrays or "fingertips" not in arrays:
        if "keypoints" not in arrays:
            missing = " and ".join(k for k in ("fingertips", "frames") if k not in arrays)
            raise HumanDataError(
                f"{path} has no `{missing}` and no `keypoints` (N, 21, 3) to build them from; add `keypoints`."
            )
        keypoints = _validated({"keypoints": arrays["keypoints"]}, str(path))["keypoints"]
        arrays.setdefault("fingertips", keypoints[:, MEDIAPIPE_TIPS])
        arrays.setdefault("frames", frames_from_keypoints(keypoints))
    return HumanData(**arrays, meta=meta)


def save_human(path: str | Path, data: HumanData) -> Path:
    """Write `data` as this project's `.npz` (float32 arrays, `meta` as JSON); returns the path."""
    return write_npz(path, data.arrays(), data.meta, "human data")


NPY_ARRAY = "<npy>"  # the key `read_npz` gives the array of a plain .npy file


def read_npz(path: Path, known: tuple[str, ...], what: str) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The arrays and JSON `meta` of one of this project's `.npz` files (a plain `.npy` array comes back
    under `NPY_ARRAY`); `HumanDataError` for a missing, unreadable or foreign file."""
    if not path.is_file():
        raise HumanDataError(f"{what} file {path} does not exist; check the path.")
    try:
        loaded = np.load(path, allow_pickle=False)
    except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
        raise HumanDataError(f"{path} is not a readable .npy or .npz file ({exc}); re-export it with numpy.") from None
    if isinstance(loaded, np.ndarray):
        return {NPY_ARRAY: loaded}, {}
    with loaded:
        unknown = sorted(set(loaded.files) - set(known))
        if unknown:
            raise HumanDataError(f"{path} has unknown arrays {unknown} for {what}; keep only {list(known)}.")
        arrays = {k: loaded[k] for k in loaded.files if k != "meta"}
        meta_text = str(loaded["meta"]) if "meta" in loaded.files else "{}"
    try:
        meta = json.loads(meta_text)
    except json.JSONDecodeError:
        meta = None
    if not isinstance(meta, dict):
        raise HumanDataError(f"`meta` in {path} is not a JSON object; remove it or write the file with this package.")
    return arrays, meta


def write_npz(path: str | Path, arrays: dict[str, np.ndarray], meta: dict[str, Any], what: str) -> Path:
    """Write arrays (floats as float32) and `meta` (JSON, without its `source`) to an `.npz`."""
    path = Path(path)
    if path.suffix != ".npz":
        raise HumanDataError(f"{what} must be written to a .npz file, not {path}; change the file name.")
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {k: v.astype(np.float32) if v.dtype.kind == "f" else v for k, v in arrays.items()}
    np.savez(path, **arrays, meta=np.array(json.dumps({k: v for k, v in meta.items() if k != "source"})))
    return path


def concat(parts: list[HumanData]) -> HumanData:
    """The samples of `parts` one after another (pieces of one recording, or sets without timestamps);
    every part must hold the same arrays; `meta` comes from the first."""
    keys = parts[0].arrays().keys()
    if any(p.arrays().keys() != keys for p in parts):
        raise ValueError("all parts must hold the same arrays to be concatenated")
    return HumanData(**{k: np.concatenate([p.arrays()[k] for p in parts]) for k in keys}, meta=dict(parts[0].meta))


def rotate(data: HumanData, rotation: Rotation | np.ndarray) -> HumanData:
    """`data` seen in a wrist frame rotated by `rotation` (about the wrist): positions and frames alike."""
    matrix = rotation.as_matrix() if isinstance(rotation, Rotation) else np.asarray(rotation, dtype=np.float64)
    moved = {k: v @ matrix.T for k, v in data.arrays().items() if k in ("fingertips", "keypoints", "true_fingertips")}
    return dataclasses.replace(data, **moved, frames=matrix @ data.frames)


def scaled(data: HumanData, factor: float) -> HumanData:
    """`data` of a hand `factor` times larger, scaled about the wrist (local frames do not change)."""
    moved = {k: v * factor for k, v in data.arrays().items() if k in ("fingertips", "keypoints", "true_fingertips")}
    return dataclasses.replace(data, **moved)


def rotate_y(data: HumanData, degrees: float) -> HumanData:
    """`data` rotated about the wrist frame's y axis (the paper's calibration-sensitivity test)."""
    return rotate(data, Rotation.from_euler("y", degrees, degrees=True))
