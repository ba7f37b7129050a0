"""The paper's anchors: counts, the bending rule, t orientation, P2 interpolation and the file."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.human.anchors import (
    ANCHOR_TYPES,
    AnchorSet,
    anchor_poses,
    human_anchors,
    load_anchors,
    save_anchors,
)
from lerobot_anydexrt.human.operator import SimulatedOperator

OP = SimulatedOperator.create(0)


@pytest.fixture(scope="module")
def anchors():
    return human_anchors(OP, np.random.default_rng(0))


def test_five_poses_per_type_and_digit(anchors):
    for kind in ANCHOR_TYPES:
        assert anchors.hand_tips[kind].shape == (5, 5, 5, 3)
        assert anchors.tips(kind).shape == (5, 5, 3)
    np.testing.assert_allclose(anchors.t["bending"], np.broadcast_to([0, 0.25, 0.5, 0.75, 1], (5, 5)))


def test_bending_rule_and_lateral_sweep_exactly_when_performed_perfectly():
    q, _ = anchor_poses(OP, "bending", np.random.default_rng(0), error_deg=0.0, bending_lambda=2.0)
    for finger in range(1, 5):
        own = q[finger, :, finger]
        np.testing.assert_allclose(own[:, 0], 0.0)
        np.testing.assert_allclose(own[:, 1], np.minimum(np.arange(5) * np.pi / 8, OP.skeleton.upper[finger, 1]))
        np.testing.assert_allclose(own[:, 2], np.minimum(np.arange(5) * np.pi / 8, OP.skeleton.upper[finger, 2]))
        np.testing.assert_allclose(own[:, 3], np.arange(5) * np.pi / 16)
        others = np.delete(q[finger], finger, axis=1)
        np.testing.assert_allclose(
            others, np.clip(0.0, OP.skeleton.lower, OP.skeleton.upper)[None].repeat(5, 0)[:, np.arange(5) != finger]
        )
    lateral, _ = anchor_poses(OP, "lateral", np.random.default_rng(0), error_deg=0.0)
    own = lateral[np.arange(5), :, np.arange(5)]
    np.testing.assert_allclose(own[:, :, 1:], 0.0, atol=1e-12)
    np.testing.assert_allclose(own[:, [0, -1], 0], np.stack([OP.skeleton.lower[:, 0], OP.skeleton.upper[:, 0]], 1))


def test_lateral_t_grows_toward_the_thumb(anchors):
    exact = human_anchors(OP, np.random.default_rng(0), error_deg=0.0)
    for digit in range(5):
        order = np.argsort(exact.t["lateral"][digit])
        assert (np.diff(exact.tips("lateral")[digit, order, 1]) > 0).all()


def test_poses_are_performed_with_a_few_degrees_of_error():
    rng = np.random.default_rng(1)
    exact, _ = anchor_poses(OP, "bending", rng, error_deg=0.0)
    performed = np.concatenate([anchor_poses(OP, "bending", rng, error_deg=3.0)[0] for _ in range(10)])
    error = np.rad2deg(performed - np.tile(exact, (10, 1, 1, 1)))
    inside = (performed > OP.skeleton.lower + 1e-9) & (performed < OP.skeleton.upper - 1e-9)
    assert np.std(error[inside]) == pytest.approx(3.0, abs=0.5)


def test_interpolation_to_50_and_100_lies_on_the_anchor_polyline(anchors):
    dense = anchors.interpolated()
    assert dense.hand_tips["lateral"].shape == (5, 50, 5, 3) and dense.hand_tips["bending"].shape == (5, 100, 5, 3)
    for kind in ANCHOR_TYPES:
        for digit in range(5):
            t, tips = anchors.t[kind][digit], anchors.tips(kind)[digit]
            order = np.argsort(t)
            new_t = dense.t[kind][digit]
            assert new_t[0] == 0.0 and new_t[-1] == 1.0 and (np.diff(new_t) > 0).all()
            expected = np.stack([np.interp(new_t, t[order], tips[order, axis]) for axis in range(3)], -1)
            np.testing.assert_allclose(dense.tips(kind)[digit], expected, atol=1e-12)
    coarse = anchors.interpolated({"lateral": 5, "bending": 5})
    np.testing.assert_allclose(coarse.hand_tips["bending"], anchors.hand_tips["bending"], atol=1e-12)


def test_glove_measurement_and_rotation(anchors):
    shifted = human_anchors(OP, np.random.default_rng(0), measure=lambda q: OP.skeleton.forward(q) + [0.0, 0.0, 0.01])
    np.testing.assert_allclose(
        shifted.hand_tips["lateral"] - anchors.hand_tips["lateral"],
        np.broadcast_to([0, 0, 0.01], (5, 5, 5, 3)),
        atol=1e-12,
    )
    turned = anchors.rotated(Rotation.from_euler("y", 90, degrees=True))
    np.testing.assert_allclose(turned.tips("bending")[..., 0], anchors.tips("bending")[..., 2], atol=1e-12)


def test_file_round_trip_and_bad_files(tmp_path, anchors):
    loaded = load_anchors(save_anchors(tmp_path / "a.npz", anchors))
    for kind in ANCHOR_TYPES:
        np.testing.assert_allclose(loaded.hand_tips[kind], anchors.hand_tips[kind], atol=1e-6)
        np.testing.assert_allclose(loaded.t[kind], anchors.t[kind])
    assert loaded.meta["operator"] == 0
    np.savez(tmp_path / "half.npz", lateral_hand_tips=anchors.hand_tips["lateral"], lateral_t=anchors.t["lateral"])
    with pytest.raises(HumanDataError, match="bending_hand_tips"):
        load_anchors(tmp_path / "half.npz")
    with pytest.raises(HumanDataError, match="does not exist"):
        load_anchors(tmp_path / "none.npz")
    bad_t = {k: v * 2 for k, v in anchors.t.items()}
    with pytest.raises(HumanDataError, match=r"in \[0, 1\]"):
        AnchorSet(anchors.hand_tips, bad_t)
    with pytest.raises(HumanDataError, match="shape"):
        AnchorSet({k: v[:, :, :4] for k, v in anchors.hand_tips.items()}, anchors.t)
    with pytest.raises(HumanDataError, match="metres"):
        AnchorSet({k: v * 1000 for k, v in anchors.hand_tips.items()}, anchors.t)
