"""Per-finger normalisation of fingertip clouds into [-1, 1] without distortion (paper, appendix B).

Each finger's cloud is centred on the middle of its bounding box and divided by half of its *largest*
range, so the widest axis spans exactly [-1, 1] and the others keep their proportions. One scalar per
finger keeps directions unchanged (the motion loss and LMC compare directions) and stays finite when a
finger's samples have zero range on some axis (an Inspire finger moves in a plane): a per-axis scale
would divide by zero there.

The box and the ranges are taken along the cloud's *principal axes*, not the sensor's x, y, z (the
paper's "largest per-axis range"): principal axes turn with the cloud, so a recording through a rotated
glove frame gets the same centre (rotated) and the same scale (docs/decisions.md). The data itself is
only shifted and scaled, never rotated.

Human and robot spaces get one `Normalizer` each; the mapper works between the two normalised spaces.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import torch

from lerobot_anydexrt.errors import AnyDexRTError

Array = TypeVar("Array", np.ndarray, torch.Tensor)

# A finger whose cloud is smaller than this (metres) along every axis cannot be normalised.
MIN_EXTENT_M = 1e-6


def bounding_box(points: np.ndarray, principal_axes: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Each finger's bounding box of a cloud (N, F, 3): centre (F, 3) in the cloud's frame, ranges (F, 3).

    Along each finger's principal axes (ranges in no fixed order; the same for a rotated copy of the
    cloud, whose centre turns with it), or with `principal_axes=False` along the frame's x, y, z.
    """
    pts = np.asarray(points, dtype=np.float64)
    if not principal_axes:
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return (lo + hi) / 2.0, hi - lo
    mean = pts.mean(axis=0)
    centred = pts - mean
    # Columns of `axes` (F, 3, 3) are each finger's principal axes; `along` holds the points in them.
    _, axes = np.linalg.eigh(np.einsum("nfi,nfj->fij", centred, centred))
    along = np.einsum("nfi,fij->nfj", centred, axes)
    lo, hi = along.min(axis=0), along.max(axis=0)
    return mean + np.einsum("fij,fj->fi", axes, (lo + hi) / 2.0), hi - lo


@dataclass(frozen=True)
class Normalizer:
    """Centre (F, 3) and scale (F,) per finger; `normalize(x) = (x - centre) / scale` over (..., F, 3)."""

    center: np.ndarray
    scale: np.ndarray

    def __post_init__(self) -> None:
        center = np.asarray(self.center, dtype=np.float64)
        scale = np.asarray(self.scale, dtype=np.float64)
        if center.ndim != 2 or center.shape[1] != 3 or scale.shape != (center.shape[0],):
            raise AnyDexRTError(
                f"A normaliser needs centres of shape (F, 3) and scales of shape (F,), got {center.shape} and "
                f"{scale.shape}."
            )
        if not (np.all(np.isfinite(center)) and np.all(np.isfinite(scale)) and np.all(scale > 0)):
            raise AnyDexRTError("A normaliser needs finite centres and positive finite scales.")
        object.__setattr__(self, "center", center)
        object.__setattr__(self, "scale", scale)

    @property
    def n_fingers(self) -> int:
        return self.center.shape[0]

    @classmethod
    def fit(cls, points: np.ndarray, names: tuple[str, ...] | None = None, principal_axes: bool = True) -> Normalizer:
        """Fit on a cloud (N, F, 3); `names` only improve the error for a degenerate finger; the box is
        taken along the principal axes unless `principal_axes=False` (see `bounding_box`)."""
        pts = np.asarray(points, dtype=np.float64)
        if pts.ndim != 3 or pts.shape[-1] != 3 or pts.shape[0] == 0:
            raise AnyDexRTError(f"Fingertip points must have shape (N, F, 3) with N > 0, got {pts.shape}.")
        if not np.all(np.isfinite(pts)):
            raise AnyDexRTError("Fingertip points contain NaN or infinite values; clean the data before training.")
        center, ranges = bounding_box(pts, principal_axes)
        extent = ranges.max(axis=-1)
        flat = np.flatnonzero(extent < MIN_EXTENT_M)
        if flat.size:
            which = names[flat[0]] if names is not None else f"number {flat[0]}"
            raise AnyDexRTError(
                f"Finger {which} does not move in the data (all its fingertips coincide), so it cannot be normalised."
            )
        return cls(center=center, scale=extent / 2.0)

    def _stats(self, like: Array) -> tuple[Array, Array]:
        if isinstance(like, torch.Tensor):
            return (
                torch.as_tensor(self.center, dtype=like.dtype, device=like.device),
                torch.as_tensor(self.scale, dtype=like.dtype, device=like.device)[:, None],
            )
        dtype = like.dtype if np.issubdtype(like.dtype, np.floating) else np.float64
        return self.center.astype(dtype), self.scale[:, None].astype(dtype)

    def _check(self, x: Array) -> None:
        if x.shape[-2:] != (self.n_fingers, 3):
            raise AnyDexRTError(f"Expected fingertips of shape (..., {self.n_fingers}, 3), got {tuple(x.shape)}.")

    def normalize(self, x: Array) -> Array:
        """Metres (..., F, 3) -> normalised (..., F, 3); numpy in, numpy out; torch in, torch out."""
        x = x if isinstance(x, torch.Tensor) else np.asarray(x)
        self._check(x)
        center, scale = self._stats(x)
        return (x - center) / scale

    def denormalize(self, y: Array) -> Array:
        """Normalised (..., F, 3) -> metres (..., F, 3)."""
        y = y if isinstance(y, torch.Tensor) else np.asarray(y)
        self._check(y)
        center, scale = self._stats(y)
        return y * scale + center

    def subset(self, fingers: slice | list[int]) -> Normalizer:
        """The normaliser of some fingers (e.g. the first F human fingers for an F-finger robot)."""
        return Normalizer(center=self.center[fingers], scale=self.scale[fingers])

    def for_inputs_scaled_by(self, factor: float) -> Normalizer:
        """The normaliser that reads `x` as this one reads `factor * x` (a hand scaled about the wrist)."""
        return Normalizer(center=self.center / factor, scale=self.scale / factor)

    def to_dict(self) -> dict[str, Any]:
        """Plain lists for the JSON manifest."""
        return {"center": self.center.tolist(), "scale": self.scale.tolist()}

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Normalizer:
        try:
            return cls(
                center=np.asarray(data["center"], dtype=np.float64), scale=np.asarray(data["scale"], dtype=np.float64)
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise AnyDexRTError(f"Normalisation statistics are malformed ({exc}); re-train the retargeter.") from exc
