"""Augmented contact batches keep each pair's thumb distance (up to the hand scale) and are seeded."""

from __future__ import annotations

import torch

from lerobot_anydexrt.retarget.contact_augmentation import augment_pinch_batch, random_rotations


def test_rotations_are_proper():
    r = random_rotations(64, torch.Generator().manual_seed(0))
    torch.testing.assert_close(r @ r.transpose(1, 2), torch.eye(3).expand(64, 3, 3), atol=1e-5, rtol=0)
    torch.testing.assert_close(torch.linalg.det(r), torch.ones(64), atol=1e-5, rtol=0)


def test_thumb_distances_scale_with_the_hand_and_nothing_else():
    tips = torch.randn(256, 5, 3, generator=torch.Generator().manual_seed(1)) * 0.05
    out = augment_pinch_batch(tips, 0.03, 0.15, torch.Generator().manual_seed(2))
    before = (tips[:, 1:] - tips[:, :1]).norm(dim=-1)
    after = (out[:, 1:] - out[:, :1]).norm(dim=-1)
    ratio = after / before
    assert torch.allclose(ratio, ratio[:, :1].expand_as(ratio), atol=1e-4)  # one scale per row
    assert ratio.min() >= 0.85 - 1e-5 and ratio.max() <= 1.15 + 1e-5 and ratio.std() > 0.01
    assert not torch.allclose(out[:, 0], tips[:, 0])  # moved
    unchanged = augment_pinch_batch(tips, 0.0, 0.0, torch.Generator().manual_seed(2))
    torch.testing.assert_close(unchanged[:, 0], tips[:, 0])
    torch.testing.assert_close((unchanged[:, 1:] - unchanged[:, :1]).norm(dim=-1), before)


def test_same_generator_seed_same_batch():
    tips = torch.randn(32, 5, 3, generator=torch.Generator().manual_seed(3))
    a = augment_pinch_batch(tips, 0.03, 0.15, torch.Generator().manual_seed(4))
    b = augment_pinch_batch(tips, 0.03, 0.15, torch.Generator().manual_seed(4))
    torch.testing.assert_close(a, b)
