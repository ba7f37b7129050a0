"""The simulated glove: exact when ideal, the paper's pinch gap when realistic, a stream with drops."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.human.glove import PRESETS, SimulatedGlove, glove_preset
from lerobot_anydexrt.human.operator import operators, synergy_poses
from lerobot_anydexrt.human.pinch import pinch_labels, pinch_poses


@pytest.fixture(scope="module")
def pinches():
    """Touching poses of three operators."""
    return [(op, pinch_poses(op, 60, np.random.default_rng(op.index))) for op in operators(3)]


def _touch_gap(op, q, preset):
    reading = SimulatedGlove(op, preset, seed=1).measure(q)
    tips = reading.measured.fingertips
    gaps = np.linalg.norm(tips[:, 1:] - tips[:, :1], axis=-1)
    return gaps[reading.measured.labels]


def test_ideal_glove_measures_the_truth(pinches):
    op, q = pinches[0]
    reading = SimulatedGlove(op, "ideal").measure(q)
    np.testing.assert_allclose(reading.measured.keypoints, op.skeleton.forward(q), atol=1e-6)
    assert not reading.dropped.any()
    assert np.median(_touch_gap(op, q, "ideal")) < 0.002


def test_realistic_glove_measures_touching_tips_apart(pinches):
    """notes/human-hand.md: touching pairs read 10-17 mm apart (median) through a simulated glove."""
    manus = np.concatenate([_touch_gap(op, q, "manus") for op, q in pinches])
    noisy = np.concatenate([_touch_gap(op, q, "noisy") for op, q in pinches])
    assert 0.008 < np.median(manus) < 0.02
    assert np.median(noisy) > np.median(manus)


def test_labels_and_true_tips_are_the_truth(pinches):
    op, q = pinches[1]
    reading = SimulatedGlove(op, "noisy", seed=2).measure(q)
    true_kp = op.skeleton.forward(q)
    np.testing.assert_array_equal(reading.measured.labels, pinch_labels(true_kp))
    np.testing.assert_allclose(reading.measured.true_fingertips, reading.true.fingertips)
    np.testing.assert_allclose(reading.true.keypoints, true_kp, atol=1e-6)
    assert not np.allclose(reading.measured.keypoints, true_kp, atol=1e-3)


def test_sessions_repeat_per_seed_and_differ_across_seeds():
    op = operators(1)[0]
    q = synergy_poses(op, 50, np.random.default_rng(0))
    a, b, c = (SimulatedGlove(op, "manus", seed=s).measure(q).measured.keypoints for s in (5, 5, 6))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_dropped_frames_repeat_the_last_one_across_calls():
    op = operators(1)[0]
    q = synergy_poses(op, 3000, np.random.default_rng(0))
    glove = SimulatedGlove(op, "noisy", seed=0)
    first, second = glove.measure(q[:1500]), glove.measure(q[1500:])
    dropped = np.concatenate([first.dropped, second.dropped])
    assert 0.04 < dropped.mean() < 0.12  # noisy: 8 %
    kp = np.concatenate([first.measured.keypoints, second.measured.keypoints])
    rows = np.flatnonzero(dropped)
    np.testing.assert_array_equal(kp[rows], kp[rows - 1])
    assert not np.allclose(kp[~dropped][1:], kp[~dropped][:-1])


def test_held_poses_never_repeat_so_each_label_belongs_to_its_own_fingertips(pinches):
    op, q = pinches[2]
    reading = SimulatedGlove(op, "noisy", seed=0).measure(q, held=True)
    assert not reading.dropped.any()
    kp = reading.measured.keypoints
    assert not np.isclose(kp[1:], kp[:-1]).all(axis=(1, 2)).any()


def test_presets():
    assert {"ideal", "manus", "noisy"} <= set(PRESETS)
    with pytest.raises(AnyDexRTError, match="ideal, manus, noisy"):
        glove_preset("cyber")
