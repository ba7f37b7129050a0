"""The numpy fingertip FK: the same tips as `HandModel.fingertips`, Jacobians equal to finite differences."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.hands.finger_fk import FingerKinematics


@pytest.mark.parametrize("name", ["wuji", "inspire", "shadow"])  # plain chains, mimic joints, shared wrist joints
def test_tips_and_jacobians_match_the_hand_model(name):
    hand = load_hand(name)
    q = np.random.default_rng(0).uniform(hand.lower, hand.upper, (4, hand.dof))
    fingers = np.arange(len(hand.fingers))
    tips, jacobian = FingerKinematics(hand).tips_and_jacobians(q, fingers)
    np.testing.assert_allclose(tips, hand.fingertips(q), atol=1e-12)
    step = 1e-6
    numeric = np.stack(
        [
            (hand.fingertips(q + step * np.eye(hand.dof)[d]) - hand.fingertips(q - step * np.eye(hand.dof)[d]))
            / (2 * step)
            for d in range(hand.dof)
        ],
        axis=-1,
    )
    np.testing.assert_allclose(jacobian, numeric, atol=1e-6)
    some, some_jac = FingerKinematics(hand).tips_and_jacobians(q[:1], fingers[[0, 2]])  # a subset of the fingers
    np.testing.assert_allclose(some[0], tips[0, [0, 2]], atol=1e-12)
    np.testing.assert_allclose(some_jac[0], jacobian[0, [0, 2]], atol=1e-12)
