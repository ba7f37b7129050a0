"""Augmented batches for the contact classifier f_c, so it recognises pinches of operators it never saw.

A classifier trained on one operator's glove recording learns where *that* operator's pinches sit and in
which direction *that* glove misreads them (touching tips read ~1 cm apart), and misses other operators'
pinches (docs/decisions.md). What stays the same across hands and gloves is that a pinch brings
the two tips close, wherever the hand is. Each training pair is therefore moved as a whole (a random
shift), scaled about the wrist (hand size), and the thumb-to-finger vector turned to a random direction
about the thumb tip (the glove's error has no fixed direction); its length, and so the label, is kept
up to the scale. Gloves also read pinches wider for some operators and pairs than for the training
operator (thumb-ring: ~1 cm for operator 0, ~2 cm for others), so `widen_pinches` adds a copy of every
pinching pair with its finger moved away from the thumb before training.
"""

from __future__ import annotations

import numpy as np
import torch


def widen_pinches(tips: np.ndarray, labels: np.ndarray, widen_m: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Contact tips (N, F, 3) and labels (N, F - 1) plus, per pair, a copy of each row labelled pinching with
    that finger moved U(0, widen_m) further from the thumb tip (same labels); nothing added when widen_m is 0."""
    tips, labels = np.asarray(tips, np.float64), np.asarray(labels)
    if widen_m <= 0:
        return tips, labels
    rng = np.random.default_rng([seed, 7])
    new_tips, new_labels = [tips], [labels]
    for pair in range(labels.shape[1]):
        rows = labels[:, pair] > 0
        moved = tips[rows].copy()
        axis = moved[:, pair + 1] - moved[:, 0]
        axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
        moved[:, pair + 1] += axis * rng.uniform(0.0, widen_m, size=(len(moved), 1))
        new_tips.append(moved)
        new_labels.append(labels[rows])
    return np.concatenate(new_tips), np.concatenate(new_labels)


def random_rotations(n: int, generator: torch.Generator) -> torch.Tensor:
    """n rotation matrices (n, 3, 3), uniform over SO(3) (normalised Gaussian quaternions)."""
    w, x, y, z = torch.nn.functional.normalize(torch.randn(n, 4, generator=generator), dim=-1).unbind(-1)
    return torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        dim=-1,
    ).reshape(n, 3, 3)


def augment_pinch_batch(tips: torch.Tensor, shift_m: float, scale: float, generator: torch.Generator) -> torch.Tensor:
    """Fingertips (B, F, 3) in metres, wrist frame, thumb first -> the same batch augmented row by row.

    Per row: scale about the wrist by U(1 - scale, 1 + scale), shift by U(-shift_m, shift_m) per axis,
    and turn every finger's offset from the thumb tip by one random rotation (distances to the thumb
    kept). Randomness only from `generator` (deterministic training).
    """
    b = tips.shape[0]
    factor = 1.0 + scale * (2.0 * torch.rand(b, 1, 1, generator=generator) - 1.0)
    shift = shift_m * (2.0 * torch.rand(b, 1, 3, generator=generator) - 1.0)
    moved = tips * factor.to(tips) + shift.to(tips)
    thumb = moved[:, :1]
    turned = torch.einsum("bij,bfj->bfi", random_rotations(b, generator).to(tips), moved[:, 1:] - thumb)
    return torch.cat([thumb, thumb + turned], dim=1)
