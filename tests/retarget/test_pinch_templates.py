"""Robot pinch templates: generated thumb-finger contacts, and snapping only for confident pairs."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.retarget.pinch_templates import PinchTemplates
from tests.retarget._fixtures import wuji_pinch_setup


@pytest.fixture(scope="module")
def setup():
    return wuji_pinch_setup()


def test_every_pair_gets_touching_templates(setup):
    hand, solver, templates = setup
    assert len(templates.pairs) == len(hand.fingers) - 1
    for pair in templates.pairs:
        assert len(pair.q) > 0
        q = np.repeat(solver.neutral[None], len(pair.q), axis=0)
        q[:, pair.joints] = pair.q
        tips = hand.fingertips(q)
        assert np.linalg.norm(tips[:, 0] - tips[:, pair.finger], axis=-1).max() <= 2e-3 + 1e-6
        np.testing.assert_allclose(np.concatenate([tips[:, 0], tips[:, pair.finger]], -1), pair.tips, atol=1e-9)


def test_snap_closes_the_confident_pair_only(setup):
    hand, solver, templates = setup
    pair = templates.pairs[0]  # thumb-index
    mapped = pair.tips[:1].reshape(1, 2, 3).mean(1, keepdims=True) + np.zeros((1, len(hand.fingers), 3))
    mapped[0, 2:] = hand.fingertips(solver.neutral)[2:]
    q = solver.solve(mapped)
    low = np.full((1, len(hand.fingers) - 1), 0.1)
    np.testing.assert_array_equal(templates.snap(q, mapped, low, solver), q)
    high = low.copy()
    high[0, 0] = 0.9
    snapped = templates.snap(q, mapped, high, solver)
    tips = hand.fingertips(snapped[0])
    assert np.linalg.norm(tips[0] - tips[1]) <= 2e-3 + 1e-6
    untouched = np.setdiff1d(np.arange(hand.dof), pair.joints)
    np.testing.assert_array_equal(snapped[0, untouched], q[0, untouched])


def test_a_second_pinching_finger_closes_onto_the_snapped_thumb(setup):
    hand, solver, templates = setup
    pair = templates.pairs[0]  # thumb-index wins; thumb-middle pinches too (a tripod)
    mapped = np.repeat(hand.fingertips(solver.neutral)[None], 1, axis=0)
    mapped[0, [0, 1]] = pair.tips[0].reshape(2, 3)
    q = solver.solve(mapped)
    scores = np.array([[0.95, 0.8, 0.1, 0.1]])
    tips = hand.fingertips(templates.snap(q, mapped, scores, solver)[0])
    assert np.linalg.norm(tips[0] - tips[1]) <= 2e-3 + 1e-6
    assert np.linalg.norm(tips[0] - tips[2]) < 0.01  # the middle finger reaches the thumb tip
    ring = solver.own[3]
    np.testing.assert_array_equal(templates.snap(q, mapped, scores, solver)[0, ring], q[0, ring])


def test_templates_round_trip_through_tensors(setup):
    hand, _, templates = setup
    again = PinchTemplates.from_tensors(templates.to_tensors(), len(hand.fingers))
    for a, b in zip(templates.pairs, again.pairs):
        np.testing.assert_array_equal(a.q, b.q)
        np.testing.assert_array_equal(a.joints, b.joints)
