"""Joint samplers: limits, no hyperextension, abduction range, DIP coupling, fixed joints, reproducibility, registry."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands.samplers import SAMPLERS, human_like_limits, register_sampler, sample_joints
from lerobot_anydexrt.hands.spec import DEFAULT_ABDUCTION_LIMIT_DEG

N = 2000


@pytest.mark.parametrize("sampler", ["uniform", "human_like"])
def test_samples_stay_within_limits_and_hold_fixed_joints(hands, sampler):
    for hand in hands.values():
        q = sample_joints(hand, sampler, N, seed=1)
        assert q.shape == (N, hand.dof)
        assert np.all(q >= hand.lower - 1e-12) and np.all(q <= hand.upper + 1e-12)
        for name, value in hand.fixed_joints.items():
            assert np.all(q[:, hand.joint_names.index(name)] == value)


def test_uniform_covers_the_whole_range(hands):
    hand = hands["leap"]
    q = sample_joints(hand, "uniform", N)
    span = (q.max(0) - q.min(0)) / (hand.upper - hand.lower)
    assert np.all(span > 0.95)
    neutral = hand.neutral_q()
    assert np.any(q < neutral - 0.1)  # hyperextended samples exist (LEAP joints go below 0)


def test_human_like_never_hyperextends_a_flexion_joint(hands):
    for hand in hands.values():
        q = sample_joints(hand, "human_like", N, seed=2)
        neutral = hand.neutral_q()
        for roles in hand.roles.values():
            for joint, sign in zip(roles.flexion, roles.flexion_sign):
                flexion = sign * (q[:, joint] - neutral[joint])
                assert flexion.min() >= -1e-12, (hand.name, hand.joint_names[joint])
                assert flexion.max() > 0.5 * max(
                    hand.upper[joint] - neutral[joint], neutral[joint] - hand.lower[joint]
                ), hand.joint_names[joint]


def test_human_like_keeps_finger_abduction_within_a_human_range(hands):
    limit = np.radians(DEFAULT_ABDUCTION_LIMIT_DEG)
    leap = hands["leap"]  # +-60 degree abduction joints
    q = sample_joints(leap, "human_like", N, seed=4)
    for finger in ("index", "middle", "ring"):
        (abd,) = leap.roles[finger].abduction
        assert leap.roles[finger].abduction_limit == pytest.approx(limit)
        assert np.abs(q[:, abd]).max() <= limit + 1e-12 and np.ptp(q[:, abd]) > 1.9 * limit
    thumb = list(leap.roles["thumb"].abduction)  # the thumb keeps its URDF range
    assert leap.roles["thumb"].abduction_limit is None
    np.testing.assert_array_equal(human_like_limits(leap)[1][thumb], leap.upper[thumb])
    wuji = hands["wuji"]  # +-21 degrees: already human, unchanged
    lower, upper = human_like_limits(wuji)
    abd = [j for f in wuji.fingers for j in wuji.roles[f].abduction]
    np.testing.assert_array_equal(lower[abd], wuji.lower[abd])
    np.testing.assert_array_equal(upper[abd], wuji.upper[abd])


def test_human_like_couples_dip_to_pip(hands):
    for name in ("wuji", "allegro", "leap", "shadow"):
        hand = hands[name]
        q = sample_joints(hand, "human_like", N, seed=3)
        neutral = hand.neutral_q()
        for roles in hand.roles.values():
            if roles.coupling is None:
                continue
            pip, dip, ratio = roles.coupling
            expected = np.clip(neutral[dip] + ratio * (q[:, pip] - neutral[pip]), hand.lower[dip], hand.upper[dip])
            np.testing.assert_allclose(q[:, dip], expected)
    # Independent joints stay independent: Wuji abduction is not tied to anything.
    q = sample_joints(hands["wuji"], "human_like", N, seed=3)
    abd = hands["wuji"].roles["index"].abduction[0]
    pip = hands["wuji"].roles["index"].coupling[0]
    assert abs(np.corrcoef(q[:, abd], q[:, pip])[0, 1]) < 0.1


def test_same_seed_same_samples_other_seed_other_samples(hands):
    hand = hands["xhand"]
    a, b, c = (sample_joints(hand, "human_like", 100, seed=s) for s in (7, 7, 8))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_unknown_sampler_and_bad_n_are_clear_errors(hands):
    with pytest.raises(AnyDexRTError, match=r"unknown joint sampler 'gaussian'; use one of: uniform, human_like"):
        sample_joints(hands["wuji"], "gaussian", 10)
    with pytest.raises(AnyDexRTError, match=r"at least 1"):
        sample_joints(hands["wuji"], "uniform", 0)


def test_registered_samplers_are_found_by_name(hands, monkeypatch):
    monkeypatch.setattr("lerobot_anydexrt.hands.samplers.SAMPLERS", dict(SAMPLERS))  # restored after the test

    @register_sampler("neutral")
    def neutral(hand, n, rng):
        return np.tile(hand.neutral_q(), (n, 1))

    np.testing.assert_array_equal(
        sample_joints(hands["leap"], "neutral", 3), np.tile(hands["leap"].neutral_q(), (3, 1))
    )


def test_headroom_squeezes_each_joint_into_the_middle_of_its_range(hands):
    hand = hands["leap"]
    plain = sample_joints(hand, "human_like", N, seed=5)
    inner = sample_joints(hand, "human_like", N, seed=5, headroom=0.1)
    lower, span = plain.min(0), np.ptp(plain, axis=0)
    np.testing.assert_allclose(inner.min(0), lower + 0.1 * span, atol=1e-12)
    np.testing.assert_allclose(inner.max(0), lower + 0.9 * span, atol=1e-12)
    np.testing.assert_array_equal(np.argsort(inner[:, 0]), np.argsort(plain[:, 0]))  # the same poses, squeezed
    np.testing.assert_array_equal(sample_joints(hand, "human_like", N, seed=5, headroom=0.0), plain)
    for bad in (-0.1, 0.5):
        with pytest.raises(AnyDexRTError, match=r"headroom is a fraction of each joint's range in \[0, 0.5\)"):
            sample_joints(hand, "human_like", 10, headroom=bad)
