"""Augmented batches for the contact classifier f_c, so it recognises pinches of operators it never saw.

A classifier trained on one operator's glove recording learns where *that* operator's pinches sit and in
which direction *that* glove misreads them (touching tips read ~1 cm apart), and misses other operators'
pinches (docs/decisions.md). What stays the same across hands and gloves is that a pinch brings
the two tips close, wherever the hand is. Each training pair is therefore moved as a whole (a random
shift), scaled about the wrist (hand size), and the thumb-to-finger vector turned to a random direction
about the thumb tip (the glove's error has no fixed direction); its length, and so the label, is kept
up to the scale.
"""

from __future__ import annotations

import torch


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
