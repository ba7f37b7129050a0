"""The runtime `Retargeter`: pipeline shapes, numpy mapper == torch mapper, statefulness, pinch snapping
switch, and no command from garbage input."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from tests.retarget._fixtures import human_frames, untrained_retargeter


@pytest.fixture(scope="module")
def pair():
    return untrained_retargeter()


def test_shapes_of_every_entry_point(pair):
    r, _ = pair
    x = human_frames(7)
    n_f, d = len(r.hand.fingers), r.hand.dof
    assert r.map_fingertips(x).shape == (7, n_f, 3)
    assert r.map_fingertips(x.reshape(7, 1, 5, 3)).shape == (7, 1, n_f, 3)
    assert r.contact(x).shape == (7, n_f - 1)
    assert r.retarget_batch(x).shape == (7, d)
    assert r.retarget(x[0]).shape == (d,)
    assert r.joint_names == list(r.hand.joint_names)


def test_numpy_runtime_matches_the_torch_networks(pair):
    r, trained = pair
    x = human_frames(50)
    np.testing.assert_allclose(r.map_fingertips(x), trained.map_fingertips(x), atol=1e-5)
    np.testing.assert_allclose(r.contact(x), trained.contact_probability(x), atol=1e-5)


def test_retarget_is_stateful_and_reset_forgets(pair):
    from lerobot_anydexrt.retarget.retargeter import BatchState

    r, _ = pair
    x = human_frames(30, seed=1)
    r.reset()
    first = r.retarget(x[0])
    contact = r._contact_state
    after_first = BatchState(
        first[None], contact.weights[None].copy(), contact.offsets[None].copy(), contact.partner[None]
    )
    stream = [r.retarget(f) for f in x[1:]]
    r.reset()
    again = [r.retarget(f) for f in x]
    np.testing.assert_array_equal(np.stack(stream), np.stack(again[1:]))
    # each stateful frame is the batch step from the previous frame's state; the per-frame path maps in
    # float32 (FrameNet), the batch path in float64: blended joints agree to float32
    np.testing.assert_allclose(stream[0], r.step_batch(x[1:2], after_first)[0][0], atol=1e-5)
    r.use_contact = False  # without contact state, a first frame is the batch's held frame
    r.reset()
    np.testing.assert_allclose(r.retarget(x[0]), r.retarget_batch(x[:1])[0], atol=1e-5)
    r.use_contact = True


def test_other_solver_settings_use_the_same_table_and_forget_the_state(pair):
    from lerobot_anydexrt.retarget.solver import SolverConfig

    r, _ = pair
    x = human_frames(20, seed=3)
    default = r.solver.config
    blended = r.retarget_batch(x)
    r.retarget(x[0])
    r.use_solver(SolverConfig(blend=1))
    try:
        assert r._last is None and r.solver.config.blend == 1
        nearest = r.retarget_batch(x)
        assert not np.allclose(nearest, blended)
    finally:
        r.use_solver(default)
    np.testing.assert_array_equal(r.retarget_batch(x), blended)


def test_contact_switch_changes_only_pinching_frames(pair):
    r, _ = pair
    x = human_frames(200, seed=2)
    scores = r.contact(x)
    with_contact = r.retarget_batch(x)
    r.use_contact = False
    try:
        without = r.retarget_batch(x)
    finally:
        r.use_contact = True
    quiet = scores.max(-1) <= 0.5
    np.testing.assert_array_equal(with_contact[quiet], without[quiet])


@pytest.mark.parametrize(
    "bad",
    [np.full((5, 3), np.nan), np.full((5, 3), np.inf), np.zeros((4, 3)), np.zeros(15), np.zeros((1, 5, 3))],
)
def test_garbage_input_raises_and_keeps_state(pair, bad):
    from lerobot_anydexrt.retarget.retargeter import BatchState

    r, _ = pair
    r.reset()
    good = human_frames(1)[0]
    before = r.retarget(good)
    contact = r._contact_state
    state = BatchState(before[None], contact.weights[None].copy(), contact.offsets[None].copy(), contact.partner[None])
    with pytest.raises(AnyDexRTError):
        r.retarget(bad)
    np.testing.assert_allclose(r.retarget(good), r.step_batch(good[None], state)[0][0], atol=1e-5)


def test_batch_input_checks(pair):
    r, _ = pair
    with pytest.raises(AnyDexRTError, match="NaN"):
        r.retarget_batch(np.full((2, 5, 3), np.nan))
    with pytest.raises(AnyDexRTError, match=r"\(N, 5, 3\)"):
        r.retarget_batch(np.zeros((5, 3)))


def test_without_a_classifier_contact_is_refused():
    r, _ = untrained_retargeter(with_contact=False)
    assert r.use_contact is False
    with pytest.raises(AnyDexRTError, match="contact"):
        r.contact(human_frames(2))
    assert r.retarget(human_frames(1)[0]).shape == (r.hand.dof,)


def test_the_single_frame_float32_net_matches_the_batched_path(pair):
    from lerobot_anydexrt.retarget.numpy_mlp import FrameNet

    r, _ = pair
    net = FrameNet(r.mapper, r.classifier, r.human_norm, r.robot_norm)
    x = human_frames(20, seed=3)
    out = np.stack([net(frame).copy() for frame in x])  # (N, F + P, 3)
    n_f = len(r.hand.fingers)
    np.testing.assert_allclose(out[:, :n_f], r.map_fingertips(x), atol=1e-5)
    scores = 1.0 / (1.0 + np.exp(-out[:, n_f:, 0].astype(np.float64)))
    np.testing.assert_allclose(scores, r.contact(x), atol=1e-4)


def test_matching_an_operator_scales_their_hand_to_the_training_hand():
    r, trained = untrained_retargeter()
    trained.palm_length_m = 0.09
    from lerobot_anydexrt.retarget import Retargeter

    matched = Retargeter.from_trained(trained, r.hand, templates=r.templates)
    x = human_frames(16, seed=5)
    assert matched.set_operator(0.075) == pytest.approx(1.2)
    assert matched.set_operator(None) == 1.0 and matched.set_operator(0.075) == pytest.approx(1.2)
    reference = Retargeter.from_trained(trained, r.hand, templates=r.templates)  # not matched: factor 1
    np.testing.assert_allclose(matched.map_fingertips(x), reference.map_fingertips(1.2 * x), atol=1e-9)
    np.testing.assert_allclose(matched.contact(x), reference.contact(1.2 * x), atol=1e-9)
    np.testing.assert_allclose(matched.retarget_batch(x), reference.retarget_batch(1.2 * x), atol=1e-9)
    matched.reset()
    reference.reset()
    for frame in x[:4]:  # the single-frame float32 path folds the factor in as well
        np.testing.assert_allclose(matched.retarget(frame), reference.retarget(1.2 * frame), atol=1e-6)


@pytest.mark.parametrize("palm", [0.0, -0.08, 80.0, float("nan"), "big"])
def test_an_implausible_operator_palm_is_refused(pair, palm):
    r, trained = pair
    trained.palm_length_m = 0.09
    from lerobot_anydexrt.retarget import Retargeter

    matched = Retargeter.from_trained(trained, r.hand, templates=r.templates)
    trained.palm_length_m = None
    with pytest.raises(AnyDexRTError, match="palm length"):
        matched.set_operator(palm)
    assert matched.operator_scale == 1.0


def test_without_a_known_training_hand_no_operator_is_scaled(pair):
    r, _ = pair
    assert r.palm_length_m is None and r.set_operator(0.07) == 1.0


@pytest.mark.parametrize("scale", [1e300, 1e6, -1e30])
def test_far_input_is_one_sentence_not_an_index_error(pair, scale):
    r, _ = pair
    x = human_frames(2) * scale
    for call in (lambda: r.retarget(x[0]), lambda: r.retarget_batch(x), lambda: r.map_fingertips(x)):
        with pytest.raises(AnyDexRTError, match="metres"):
            call()


def test_output_is_clamped_to_the_joint_limits_whatever_the_artifact_holds(monkeypatch):
    """A tampered artifact (templates or table +50 rad) never yields joints beyond the limits."""
    r, _ = untrained_retargeter()
    solve_one, solve = r.solver.solve_one, r.solver.solve
    monkeypatch.setattr(r.solver, "solve_one", lambda *a, **k: solve_one(*a, **k) + 50.0)
    monkeypatch.setattr(r.solver, "solve", lambda *a, **k: solve(*a, **k) - 50.0)
    x = human_frames(20, seed=3)
    lower, upper = np.asarray(r.hand.lower), np.asarray(r.hand.upper)
    r.use_contact = False  # the solver's answer only (snapped pinches come from the templates checked at load)
    np.testing.assert_array_equal(r.retarget_batch(x), np.broadcast_to(lower, (20, len(lower))))
    for frame in x:
        np.testing.assert_array_equal(r.retarget(frame), upper)
