"""Augmented contact batches keep each pair's thumb distance (up to the hand scale) and are seeded."""

from __future__ import annotations

import numpy as np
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


def test_widened_pinches_are_copies_of_pinching_pairs_with_the_finger_moved_away():
    from lerobot_anydexrt.retarget.contact_augmentation import widen_pinches

    rng = np.random.default_rng(0)
    tips = rng.normal(scale=0.05, size=(40, 5, 3))
    labels = (rng.random((40, 4)) < 0.3).astype(np.float32)
    out_tips, out_labels = widen_pinches(tips, labels, 0.015, seed=0)
    assert len(out_tips) == len(out_labels) == 40 + int(labels.sum())
    np.testing.assert_array_equal(out_tips[:40], tips)
    start = 40
    for pair in range(4):
        rows = np.flatnonzero(labels[:, pair] > 0)
        copies = out_tips[start : start + len(rows)]
        np.testing.assert_array_equal(out_labels[start : start + len(rows)], labels[rows])
        before = np.linalg.norm(tips[rows, pair + 1] - tips[rows, 0], axis=-1)
        after = np.linalg.norm(copies[:, pair + 1] - copies[:, 0], axis=-1)
        assert ((after - before) >= 0).all() and ((after - before) <= 0.015 + 1e-12).all()
        others = [f for f in range(5) if f != pair + 1]
        np.testing.assert_array_equal(copies[:, others], tips[rows][:, others])
        start += len(rows)
    same_tips, same_labels = widen_pinches(tips, labels, 0.0, seed=0)
    np.testing.assert_array_equal(same_tips, tips)
    np.testing.assert_array_equal(same_labels, labels)
