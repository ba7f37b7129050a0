"""Simulated operators: identity per (population, index), variation between people, pose samplers."""

import numpy as np
import pytest

from lerobot_anydexrt.human.operator import (
    DIP_PIP_RATIO_RANGE,
    SCALE_RANGE,
    SimulatedOperator,
    exploration_poses,
    operators,
    smooth_trajectory,
    synergy_poses,
    uniform_poses,
)
from lerobot_anydexrt.human.skeleton import HandSkeleton

SAMPLERS = (uniform_poses, synergy_poses, exploration_poses)


def test_same_index_same_person_and_people_differ():
    a, b = SimulatedOperator.create(3), SimulatedOperator.create(3)
    np.testing.assert_array_equal(a.skeleton.segment_lengths, b.skeleton.segment_lengths)
    np.testing.assert_array_equal(a.skeleton.upper, b.skeleton.upper)
    assert a.dip_pip_ratio == b.dip_pip_ratio
    crowd = operators(8)
    assert len({round(op.scale, 6) for op in crowd}) == 8
    assert all(SCALE_RANGE[0] <= op.scale <= SCALE_RANGE[1] for op in crowd)
    assert all(DIP_PIP_RATIO_RANGE[0] <= op.dip_pip_ratio <= DIP_PIP_RATIO_RANGE[1] for op in crowd)
    assert operators(2, start=3)[0].scale == a.scale
    assert SimulatedOperator.create(3, population_seed=1).scale != a.scale


def test_people_vary_beyond_scale():
    average = HandSkeleton.from_anthropometry()
    for op in operators(4):
        proportions = op.skeleton.segment_lengths / op.scale / average.segment_lengths
        assert 0.005 < np.std(proportions) < 0.08  # a few percent per segment
        assert not np.allclose(op.skeleton.upper, average.upper)  # own ranges of motion


@pytest.mark.parametrize("sampler", SAMPLERS)
def test_samplers_stay_in_range_and_repeat_per_seed(sampler):
    op = SimulatedOperator.create(1)
    q = sampler(op, 500, np.random.default_rng(7))
    assert q.shape == (500, 5, 4)
    assert (q >= op.skeleton.lower - 1e-12).all() and (q <= op.skeleton.upper + 1e-12).all()
    np.testing.assert_array_equal(q, sampler(op, 500, np.random.default_rng(7)))
    assert not np.array_equal(q, sampler(op, 500, np.random.default_rng(8)))


def test_synergies_couple_fingers_and_dip_follows_pip():
    op = SimulatedOperator.create(1)
    rng = np.random.default_rng(0)
    synergy, uniform = synergy_poses(op, 3000, rng), uniform_poses(op, 3000, rng)
    assert np.corrcoef(synergy[:, 1, 1], synergy[:, 3, 1])[0, 1] > 0.4  # index and ring close together
    assert abs(np.corrcoef(uniform[:, 1, 1], uniform[:, 3, 1])[0, 1]) < 0.1
    inside = synergy[:, 2, 2] * op.dip_pip_ratio < op.skeleton.upper[2, 3]
    slope = np.polyfit(synergy[inside, 2, 2], synergy[inside, 2, 3], 1)[0]
    assert slope == pytest.approx(op.dip_pip_ratio, abs=0.05)


def test_exploration_moves_one_digit_at_a_time():
    op = SimulatedOperator.create(2)
    q = exploration_poses(op, 3000, np.random.default_rng(0))
    bent = (q - op.skeleton.lower) / (op.skeleton.upper - op.skeleton.lower)
    far_bent = (bent[:, 1:, 2] > 0.6).sum(axis=1)  # fingers with PIP past 60 % of range
    assert (far_bent >= 2).mean() < 0.06
    assert bent[:, 1:, 2].max() > 0.95  # the moving digit reaches its range


@pytest.mark.parametrize("rate", [90.0, 120.0])
def test_trajectory_is_smooth_at_the_glove_rate(rate):
    op = SimulatedOperator.create(0)
    rng = np.random.default_rng(0)
    keyframes = synergy_poses(op, 20, rng)
    q, t = smooth_trajectory(keyframes, 600, rng, rate_hz=rate)
    np.testing.assert_allclose(np.diff(t), 1.0 / rate)
    assert t[0] == 0.0 and q.shape == (600, 5, 4)
    assert np.abs(np.diff(q, axis=0)).max() < np.deg2rad(8)  # no jumps between frames
    assert (q >= keyframes.min(0) - 1e-9).all() and (q <= keyframes.max(0) + 1e-9).all()  # no overshoot
    with pytest.raises(ValueError, match="keyframes last"):
        smooth_trajectory(keyframes[:3], 600, rng, rate_hz=rate)
