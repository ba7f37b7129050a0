"""Pinch distance and success on constructed frames."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.metrics import pinch_metrics


def _hand_with_gaps(gaps):
    """Tips (N, 5, 3): thumb at the origin, finger j at `gaps[:, j-1]` along z, others 10 cm away."""
    tips = np.zeros((len(gaps), 5, 3))
    tips[:, 1:, 0] = 0.1
    tips[:, 1 : 1 + gaps.shape[1], 0] = 0.0
    tips[:, 1 : 1 + gaps.shape[1], 2] = gaps
    return tips


def test_success_on_true_pinch_frames_only():
    # 20 frames: the operator's thumb and index touch (1 cm) in the first 10, are 5 cm apart after.
    true = _hand_with_gaps(np.r_[np.full(10, 0.01), np.full(10, 0.05)][:, None])
    robot = _hand_with_gaps(np.r_[np.full(5, 0.005), np.full(5, 0.02), np.full(10, 0.005)][:, None])
    result = pinch_metrics(true, robot)
    assert result.pairs == ("thumb-index", "thumb-middle", "thumb-ring", "thumb-pinky")
    np.testing.assert_array_equal(result.n_pinch, [10, 0, 0, 0])
    assert result.success_rate[0] == pytest.approx(0.5)
    assert result.median_distance[0] == pytest.approx(0.0125)
    assert np.isnan(result.success_rate[1:]).all() and np.isnan(result.median_distance[1:]).all()
    assert result.n_total == 10 and result.overall_success_rate == pytest.approx(0.5)


def test_pairs_and_overall_rate_on_a_four_finger_robot():
    true = _hand_with_gaps(np.full((4, 3), 0.012))  # thumb pinches index, middle and ring in every frame
    robot = _hand_with_gaps(np.array([[0.005, 0.015, 0.009]] * 4))[:, :4]
    result = pinch_metrics(true, robot)
    assert result.pairs == ("thumb-index", "thumb-middle", "thumb-ring")
    np.testing.assert_allclose(result.success_rate, [1.0, 0.0, 1.0])
    assert result.n_total == 12 and result.overall_success_rate == pytest.approx(2 / 3)
    assert result.overall_median_distance == pytest.approx(0.009)


def test_thresholds_and_no_pinch():
    true = _hand_with_gaps(np.full((3, 1), 0.03))
    assert pinch_metrics(true, true).n_total == 0 and np.isnan(pinch_metrics(true, true).overall_success_rate)
    assert pinch_metrics(true, true, pinch_distance=0.04, success_distance=0.031).overall_success_rate == 1.0


def test_pinch_rejects_bad_inputs():
    true = _hand_with_gaps(np.full((3, 1), 0.01))
    with pytest.raises(AnyDexRTError, match="shape"):
        pinch_metrics(true, true[:2])
    with pytest.raises(AnyDexRTError, match="fingers"):
        pinch_metrics(true, true[:, :1])
    bad = true.copy()
    bad[0, 0, 0] = np.inf
    with pytest.raises(AnyDexRTError, match="NaN"):
        pinch_metrics(bad, true)
