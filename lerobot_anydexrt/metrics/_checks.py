"""Input checks shared by the metrics: every bad array becomes one `AnyDexRTError` sentence.

Metrics are often run on data straight from a glove, a file or another method's output; a wrong shape or
a NaN there would otherwise surface as a broadcasting error or a silently wrong score.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError

# Rotation matrices from float32 tables are orthonormal to ~1e-6; anything far off is not a frame.
_ROTATION_TOL = 1e-3


def _shape_text(shape: tuple[int | str | None, ...]) -> str:
    return "(" + ", ".join("*" if s is None else str(s) for s in shape) + ")"


def checked(name: str, value: object, shape: tuple[int | str | None, ...]) -> np.ndarray:
    """`value` as a finite float64 array whose shape matches `shape` (ints fixed, names or None free)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise AnyDexRTError(f"{name} must be a numeric array of shape {_shape_text(shape)}: {exc}.") from None
    fits = array.ndim == len(shape) and all(
        not isinstance(want, int) or got == want for got, want in zip(array.shape, shape)
    )
    if not fits:
        raise AnyDexRTError(f"{name} must have shape {_shape_text(shape)}, got {array.shape}.")
    if array.size == 0:
        raise AnyDexRTError(f"{name} is empty; give at least one sample.")
    if not np.all(np.isfinite(array)):
        raise AnyDexRTError(f"{name} contains NaN or infinite values; drop or repair those samples first.")
    return array


def checked_frames(name: str, value: object, shape: tuple[int | str | None, ...]) -> np.ndarray:
    """Like `checked` (shape ending in 3, 3), and every matrix must be a proper rotation (columns e1, e2, e3)."""
    frames = checked(name, value, shape)
    # Unit, orthogonal e1, e2 with e3 = e1 x e2 is exactly a proper rotation; cheaper than Gram + det
    # on 100k-sample tables.
    e1, e2, e3 = frames[..., 0], frames[..., 1], frames[..., 2]
    error = max(
        np.abs((e1 * e1).sum(-1) - 1.0).max(),
        np.abs((e2 * e2).sum(-1) - 1.0).max(),
        np.abs((e1 * e2).sum(-1)).max(),
        np.abs(np.cross(e1, e2) - e3).max(),
    )
    if not error < _ROTATION_TOL:
        raise AnyDexRTError(
            f"{name} must hold right-handed rotation matrices (columns e1, e2, e3 of lerobot_anydexrt.frames)."
        )
    return frames
