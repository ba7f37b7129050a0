"""Contact refinement: graded pull toward a closed robot pinch that moves with the pair, and bounded steps."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.contact import (
    ContactConfig,
    ContactRefinement,
    contact_weights,
    hold_open,
    next_offsets,
    next_partner,
    next_weights,
    release,
)
from tests.retarget._fixtures import wuji_pinch_setup


@pytest.fixture(scope="module")
def setup():
    return wuji_pinch_setup()


def _pinch_targets(hand, solver, templates, row: int, apart_m: float) -> np.ndarray:
    """Targets (1, F, 3): thumb-index template `row`, its tips pushed `apart_m` apart; other fingers at neutral."""
    pair = templates.pairs[0]
    thumb, index = pair.tips[row, :3], pair.tips[row, 3:]
    out = np.asarray(hand.fingertips(solver.neutral), dtype=np.float64)[None].copy()
    axis = np.array([0.0, 1.0, 0.0])
    out[0, 0], out[0, 1] = thumb + axis * apart_m / 2, index - axis * apart_m / 2
    return out


def test_weights_are_graded_between_low_and_high():
    config = ContactConfig(low=0.4, high=0.8)
    apart = 0.02  # human tips between the touch rule's gap and the far gate's
    w = contact_weights(np.linspace(0, 1, 101), np.full(101, apart), config)
    assert w[:41].max() == 0 and w[80:].min() == 1
    assert (np.diff(w) >= 0).all() and 0 < contact_weights(np.array([0.6]), np.full(1, apart), config)[0] < 1


def test_a_pair_whose_human_fingers_are_far_apart_is_never_pulled():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    w = contact_weights(np.ones(5), np.array([0.0, 0.025, 0.03, 0.032, 0.06]), ContactConfig())
    assert w[0] == w[1] == 1.0 and 0.0 < w[2] < 1.0 and w[3] == w[4] == 0.0
    r, _ = untrained_retargeter()
    _confident(r, 20.0)  # the classifier is sure the thumb and index pinch ...
    frame = human_frames(1, seed=4)[0]
    frame[1] = frame[0] + [0.0, 0.06, 0.0]  # ... but they are 6 cm apart
    r.reset()
    for _ in range(5):
        r.retarget(frame)
    assert not r._contact_state.weights.any() and not r._contact_state.active


def test_a_pair_the_glove_reads_touching_is_pulled_whatever_the_classifier_says():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    config = ContactConfig()
    gaps = np.array([0.0, config.touch_gap_m, 0.011, config.touch_fade_m, 0.02])
    w = contact_weights(np.zeros(5), gaps, config)
    assert w[0] == w[1] == 1.0 and 0.0 < w[2] < 1.0 and w[3] == w[4] == 0.0
    assert not contact_weights(np.zeros(5), gaps, ContactConfig(touch_fade_m=0.0)).any()
    r, _ = untrained_retargeter()
    _confident(r, -20.0)  # the classifier is sure no pair pinches ...
    frame = human_frames(1, seed=4)[0]
    frame[1] = frame[0] + [0.0, 0.004, 0.0]  # ... but the glove reads the thumb and index 4 mm apart
    r.reset()
    for _ in range(30):
        r.retarget(frame)
    assert r._contact_state.weights[0] == 1.0 and not r._contact_state.weights[1:].any()
    _, state = r.step_batch(frame[None])
    np.testing.assert_array_equal(state.weights[0], r._contact_state.weights)


def test_the_hold_open_floor_grows_as_the_pull_fades():
    config = ContactConfig(touch_fade_m=0.0)
    gaps = np.linspace(0.0, 0.05, 201)
    grown = release(gaps, config)
    assert grown[gaps <= config.open_gap_m].max() == 0 and grown[gaps >= config.far_gap_m].min() == 1
    assert (np.diff(grown) >= 0).all()
    np.testing.assert_allclose(contact_weights(np.ones_like(gaps), gaps, config) + grown, 1.0)


def test_a_pair_the_glove_reads_open_is_held_open_by_its_finger():
    config = ContactConfig(hold_open_m=0.015)
    targets = np.zeros((1, 5, 3))
    targets[0, 1:] = [[0.004, 0, 0], [0, 0.002, 0], [0.04, 0, 0], [0, 0, 0.004]]
    gaps = np.array([[0.06, 0.005, 0.06, 0.029]])  # index open, middle pinching, ring apart already, pinky fading
    out = hold_open(targets, gaps, config)
    np.testing.assert_allclose(out[0, 1], [0.015, 0, 0])  # pushed along its own direction to the floor
    np.testing.assert_array_equal(out[0, [0, 2, 3]], targets[0, [0, 2, 3]])  # thumb, a pinch and an open pair stay
    assert 0.004 < np.linalg.norm(out[0, 4]) < 0.015 and out[0, 4, :2].tolist() == [0, 0]
    assert hold_open(targets, gaps, ContactConfig(hold_open_m=0.0)) is targets  # off: not even a copy


def test_a_pair_opening_past_the_gate_is_pushed_apart_gradually():
    config = ContactConfig()
    targets = np.zeros((1, 5, 3))
    targets[0, 1:] = [[0.002, 0, 0], [0, 0.05, 0], [0, 0.06, 0], [0, 0.07, 0]]  # only the index mapped close
    gaps = np.linspace(0.02, 0.04, 81)  # the glove opens the thumb and index by 0.25 mm a frame
    index = [hold_open(targets, np.array([[g, 0.05, 0.06, 0.07]]), config)[0, 1, 0] for g in gaps]
    assert index[0] == 0.002 and index[-1] == pytest.approx(config.hold_open_m)
    assert (np.diff(index) >= 0).all() and np.abs(np.diff(index)).max() < 0.001


def test_the_retargeter_holds_a_pair_the_glove_reads_open_apart():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    _confident(r, -20.0)  # no pair pulled: the floor alone acts
    frame = human_frames(1, seed=4)[0]
    frame[1] = frame[0] + [0.0, 0.06, 0.0]
    r.use_contact_config(ContactConfig(hold_open_m=0.0))
    gap = np.linalg.norm(np.diff(r.hand.fingertips(r.retarget(frame))[:2], axis=0))
    r.use_contact_config(ContactConfig(hold_open_m=float(gap) + 0.02))
    q = r.retarget(frame)
    assert np.linalg.norm(np.diff(r.hand.fingertips(q)[:2], axis=0)) > gap + 0.005
    np.testing.assert_allclose(r.step_batch(frame[None])[0][0], q, atol=1e-5)


def test_the_thumb_goes_to_the_best_scored_of_the_pairs_pulled_most_and_stays_within_the_margin():
    tied = np.array([1.0, 0.0, 1.0])  # thumb-index and thumb-ring both fully pulled
    assert next_partner(None, tied, np.array([0.74, 0.0, 0.78]), 0.1) == 2  # the ring scores higher
    assert next_partner(np.array(0), tied, np.array([0.74, 0.0, 0.78]), 0.1) == 0  # the index stays: within 0.1
    assert next_partner(np.array(0), tied, np.array([0.6, 0.0, 0.9]), 0.1) == 2  # the ring beats it by more
    assert next_partner(np.array(2), np.array([1.0, 0.0, 0.5]), np.array([0.6, 0.0, 0.9]), 0.1) == 0  # most pulled
    assert next_partner(np.array(2), np.zeros(3), np.ones(3), 0.1) == -1  # nothing pulled
    rows = next_partner(np.array([-1, 0]), np.stack([tied, tied]), np.array([[0.9, 0, 0.7], [0.5, 0, 0.9]]), 0.1)
    np.testing.assert_array_equal(rows, [0, 2])


def test_bad_settings_are_one_sentence():
    with pytest.raises(AnyDexRTError, match="low < high"):
        ContactConfig(low=0.8, high=0.5)
    with pytest.raises(AnyDexRTError, match="open_gap_m < far_gap_m"):
        ContactConfig(open_gap_m=0.04, far_gap_m=0.03)
    with pytest.raises(AnyDexRTError, match="touch_gap_m < touch_fade_m <= open_gap_m"):
        ContactConfig(touch_gap_m=0.01, touch_fade_m=0.03)
    with pytest.raises(AnyDexRTError, match="smoothing must lie in"):
        ContactConfig(smoothing=0.0)
    with pytest.raises(AnyDexRTError, match="partner margin be >= 0"):
        ContactConfig(partner_margin=-0.1)
    with pytest.raises(AnyDexRTError, match="ik_steps >= 0"):
        ContactConfig(ik_steps=-1)
    with pytest.raises(AnyDexRTError, match="hold_open_m is a distance"):
        ContactConfig(hold_open_m=-0.01)


def test_a_pulled_pair_closes_on_the_robot_and_an_unpulled_one_is_untouched(setup):
    hand, solver, templates = setup
    refine = ContactRefinement(templates, solver)
    targets = _pinch_targets(hand, solver, templates, 0, 0.012)
    weights = np.zeros((1, len(hand.fingers) - 1))
    np.testing.assert_array_equal(refine.refine(targets, weights), targets)
    weights[0, 0] = 1.0
    tips = hand.fingertips(solver.solve(refine.refine(targets, weights)))
    assert np.linalg.norm(tips[0, 0] - tips[0, 1]) < 0.005


def _stream(refine: ContactRefinement, frames: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Refined targets (T, F, 3) of mapped targets (T, F, 3) taken frame after frame at fixed weights (1, P)."""
    offsets, previous, out = None, None, []
    for frame in frames:
        offsets = next_offsets(
            offsets, previous, refine.offsets(frame[None], weights), weights, refine.config.smoothing
        )
        previous = weights
        out.append(refine.apply(frame[None], weights, offsets)[0])
    return np.stack(out)


def test_a_sliding_pinch_moves_the_same_way_and_stays_closed(setup):
    hand, solver, templates = setup
    refine = ContactRefinement(templates, solver)
    start = _pinch_targets(hand, solver, templates, len(templates.pairs[0].tips) // 2, 0.008)
    slide = np.array([0.0, 0.0, 0.003])  # both tips move together, 3 mm along z per frame
    weights = np.zeros((1, len(hand.fingers) - 1))
    weights[0, 0] = 1.0
    steps = np.arange(4)
    moved = start + steps[:, None, None] * slide * np.isin(np.arange(len(hand.fingers)), [0, 1])[None, :, None]
    refined = _stream(refine, moved, weights)
    gap = np.linalg.norm(refined[:, 0] - refined[:, 1], axis=-1)
    assert gap.max() < 0.003  # the targets stay closed
    contact = refined[:, :2].mean(1)
    travel = contact[-1] - contact[0]
    assert travel @ slide / (np.linalg.norm(travel) * np.linalg.norm(slide)) > 0.9  # and move with the pair


def test_one_finger_moving_moves_the_closed_pair_its_way(setup):
    hand, solver, templates = setup
    refine = ContactRefinement(templates, solver)
    start = _pinch_targets(hand, solver, templates, 0, 0.008)
    weights = np.zeros((1, len(hand.fingers) - 1))
    weights[:, 0] = 1.0
    moved = np.repeat(start, 2, 0)
    moved[1, 1] += np.array([0.004, 0.0, 0.0])  # the index alone moves 4 mm along x
    refined = _stream(refine, moved, weights)
    shift = refined[1, :2] - refined[0, :2]  # both robot tips move, about half of it, the index's way
    assert (shift[:, 0] > 0.0015).all() and (np.abs(shift[:, 1:]) < 0.001).all()
    assert np.linalg.norm(refined[1, 0] - refined[1, 1]) < 0.003


def _turn_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle (degrees) between frames (..., 3, 3) a and b."""
    cos = (np.trace(np.einsum("...ji,...jk->...ik", a, b), axis1=-2, axis2=-1) - 1) / 2
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def test_the_templates_taken_turn_the_fingertips_less_with_the_frame_weight(setup):
    hand, solver, templates = setup
    pair = templates.pairs[0]
    rows = np.linspace(0, len(pair.tips) - 1, 40).astype(int)
    targets = np.concatenate([_pinch_targets(hand, solver, templates, row, 0.02) for row in rows])
    weights = np.zeros((len(rows), len(hand.fingers) - 1))
    weights[:, 0] = 1.0
    _, open_frames = hand.forward(solver.solve(targets))
    turns = []
    for frame_weight in (0.0, 0.05):
        refine = ContactRefinement(templates, solver, ContactConfig(frame_weight_m=frame_weight, neighbours=1))
        refined = refine.refine(targets, weights)
        # the one template taken (neighbours=1): the template whose tips are the refined ones
        chosen = np.argmin(np.linalg.norm(pair.tips[None] - refined[:, None, [0, 1]].reshape(-1, 1, 6), axis=-1), 1)
        q = np.repeat(solver.neutral[None], len(rows), 0)
        q[:, pair.joints] = pair.q[chosen]
        _, closed_frames = hand.forward(q)
        turns.append(np.median(_turn_deg(closed_frames[:, :2], open_frames[:, :2])))
        np.testing.assert_allclose(refined[:, 0] - refined[:, 1], pair.tips[chosen, :3] - pair.tips[chosen, 3:])
    assert turns[1] < turns[0] - 2.0  # degrees: closed pinches nearer the open fingertips' frames


def test_a_tripod_finger_goes_where_its_own_pinch_templates_put_it(setup):
    hand, solver, templates = setup
    targets = _pinch_targets(hand, solver, templates, len(templates.pairs[0].tips) // 2, 0.01)
    targets[0, 2] = targets[0, 1] + [0.0, -0.02, 0.0]  # the middle finger 2 cm beside the index
    weights = np.zeros((1, len(hand.fingers) - 1))
    weights[0, :2] = [1.0, 0.9]  # thumb-index pinches, thumb-middle too (less)
    refined = ContactRefinement(templates, solver, ContactConfig(neighbours=1)).refine(targets, weights)
    middle = templates.pairs[1]  # the thumb-middle template whose thumb tip is nearest the contact's thumb tip
    place = middle.tips[np.argmin(np.linalg.norm(middle.tips[:, :3] - refined[0, 0], axis=-1)), 3:]
    np.testing.assert_allclose(refined[0, 2], targets[0, 2] + 0.9 * (place - targets[0, 2]), atol=1e-12)
    assert np.linalg.norm(hand.fingertips(solver.solve(refined))[0, 2] - refined[0, 2]) < 0.003  # within reach


def test_an_artifact_s_removed_settings_are_dropped():
    config = ContactConfig.from_dict({**ContactConfig().to_dict(), "follow": 0.5})
    assert config == ContactConfig()


def test_the_stateful_weight_changes_by_a_bounded_step():
    config = ContactConfig(max_weight_step=0.1, smoothing=1.0)
    scores, weights = np.array([1.0, 0.0, 0.0]), np.zeros(3)
    history = []
    for s in [scores] * 15 + [0 * scores] * 15:
        weights = next_weights(weights, s, np.full(3, 0.02), config)
        history.append(weights.copy())
    steps = np.abs(np.diff(np.array(history), axis=0))
    assert steps.max() <= 0.1 + 1e-12
    assert history[14][0] == 1.0 and history[-1][0] == 0.0 and not np.array(history)[:, 1:].any()


def test_the_smoothed_weight_eases_in_and_reaches_zero_again():
    config = ContactConfig(smoothing=0.1)
    weight, history = np.zeros(1), []
    for s in [1.0] * 40 + [0.0] * 40:
        weight = next_weights(weight, np.array([s]), np.full(1, 0.02), config)
        history.append(weight[0])
    steps = np.diff(history[:40])
    assert 0.09 < history[0] <= 0.1 and (steps >= 0).all() and (np.diff(steps) < 1e-12).all()  # eases in
    assert history[39] == 1.0 and history[-1] == 0.0  # and out, to no pull at all (the hot path skips it)


def _pinching(frames: np.ndarray) -> np.ndarray:
    """Human frames (n, 5, 3) with the index tip 2 cm from the thumb tip (a pair the gap gate lets pull and the
    touch rule leaves to the classifier)."""
    out = frames.copy()
    out[:, 1] = out[:, 0] + [0.0, -0.02, 0.0]
    return out


def _confident(r, logit: float) -> None:
    """Make the untrained retargeter's classifier say `logit` for thumb-index and -20 for the other pairs."""
    w, b = r.classifier[-1]
    r.classifier[-1] = (np.zeros_like(w), np.where(np.arange(len(b)) == 0, logit, -20.0).reshape(b.shape))
    r._use_human_normaliser(r.human_norm)


def test_the_thumb_keeps_its_partner_while_two_pinching_pairs_score_alike():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    frame = _pinching(human_frames(1, seed=4))[0]
    frame[3] = frame[0] + [0.0, 0.02, 0.0]  # the ring as close to the thumb as the index
    w, b = r.classifier[-1]

    def scores(index: float, ring: float) -> None:
        logits = np.full(b.shape, -20.0)
        logits[0], logits[2] = np.log(index / (1 - index)), np.log(ring / (1 - ring))
        r.classifier[-1] = (np.zeros_like(w), logits)
        r._use_human_normaliser(r.human_norm)

    r.reset()
    partners = []
    for index, ring in [(0.74, 0.78)] * 10 + [(0.8, 0.75)] * 10 + [(0.95, 0.6)] * 10:
        scores(index, ring)
        r.retarget(frame)
        partners.append(int(r._contact_state.partner))
    # both pairs fully pulled: the ring (scored higher) takes the thumb, keeps it while the index scores less than
    # the margin above it, and gives it up to an index scored far above it
    assert set(partners[:20]) == {2} and set(partners[20:]) == {0} and r._contact_state.weights[[0, 2]].min() == 1.0


def test_entering_and_leaving_a_pinch_moves_the_targets_in_bounded_steps():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    frame = _pinching(human_frames(1, seed=4))[0]
    mapped = r.map_fingertips(frame)
    full = r.refinement.refine(mapped[None], np.array([[1.0, 0.0, 0.0, 0.0]]))[0]
    targets = []
    r.reset()
    state = r._contact_state
    for logit in [20.0] * 50 + [-20.0] * 50:
        _confident(r, logit)
        r.retarget(frame)
        targets.append(r.refinement.apply(mapped[None], state.weights[None], state.offsets[None])[0])
    targets = np.stack(targets)
    pull = np.abs(full - mapped).max()
    assert pull > 0.005  # the refinement does move this frame's targets
    np.testing.assert_allclose(targets[49], full, atol=0.05 * pull)  # entered: (nearly) the full pull
    steps = np.abs(np.diff(np.concatenate([mapped[None], targets]), axis=0)).max(axis=(1, 2))
    assert steps.max() <= r.refinement.config.max_weight_step * pull + 1e-9
    np.testing.assert_array_equal(targets[-1], mapped)  # left: the mapped targets again
    assert not r._contact_state.active  # and the hot path skips the refinement


def test_a_frame_s_own_motion_passes_on_inside_a_pinch():
    """One finger of a held pinch moving 5 mm moves its target the same way as with the refinement off (about
    half as far: the closed pair's midpoint moves); taken as a held frame instead (no state), the pull onto
    the templates bends it."""
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    _confident(r, 20.0)
    x = _pinching(human_frames(1, seed=4))
    moved = x.copy()
    moved[0, 1] += [0.005, 0.0, 0.0]
    _, held = r.step_batch(x)
    off_motion = r.map_fingertips(moved)[0, 1] - r.map_fingertips(x)[0, 1]

    def targets(frame, state):
        return r.refinement.apply(r.map_fingertips(frame), state.weights, state.offsets)[0, 1]

    def target_motion(state):
        return targets(moved, r.step_batch(moved, state)[1]) - targets(x, held)

    def cos(a, b):
        return a @ b / np.linalg.norm(a) / np.linalg.norm(b)

    followed, frozen = target_motion(held), target_motion(None)
    assert cos(followed, off_motion) > 0.95 and np.linalg.norm(followed) > 0.4 * np.linalg.norm(off_motion)
    assert cos(frozen, off_motion) < cos(followed, off_motion) - 0.2


def test_the_batch_step_is_the_runtime_step():
    from lerobot_anydexrt.retarget.retargeter import BatchState
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    _confident(r, 20.0)
    frames = _pinching(human_frames(8, seed=5))
    r.reset()
    runtime = [r.retarget(f) for f in frames]
    state = r._contact_state
    r.reset()
    r.retarget(frames[0])
    batch = BatchState(r._last[None], state.weights[None].copy(), state.offsets[None].copy(), state.partner[None])
    for k in range(1, len(frames)):
        q, batch = r.step_batch(frames[k : k + 1], batch)
        np.testing.assert_allclose(q[0], runtime[k], atol=1e-5)


def _tracker(setup, **settings):
    from lerobot_anydexrt.retarget.contact import PinchTracker

    hand, solver, _ = setup
    return PinchTracker(solver, hand, ContactConfig(**settings))


def _closed_pinch(setup) -> tuple[np.ndarray, np.ndarray]:
    """A closed thumb-index configuration (1, D) from the middle template and its tips as targets (1, F, 3)."""
    hand, solver, templates = setup
    pair = templates.pairs[0]
    q = solver.neutral[None].copy()
    q[0, pair.joints] = pair.q[len(pair.q) // 2]
    return q, np.asarray(hand.fingertips(q), dtype=np.float64)


def _gap_and_contact(hand, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tips = np.asarray(hand.fingertips(q))
    return np.linalg.norm(tips[:, 0] - tips[:, 1], axis=-1), tips[:, :2].mean(1)


def test_a_tracked_pinch_that_slides_moves_the_same_way_and_stays_closed(setup):
    hand = setup[0]
    track = _tracker(setup)
    q, targets = _closed_pinch(setup)
    weights = np.zeros((1, len(hand.fingers) - 1))
    weights[0, 0] = 1.0
    contacts = [_gap_and_contact(hand, q)[1][0]]
    for slide in (np.array([0.0, 0.0, 0.002]), np.array([0.0, 0.002, 0.0])):  # sliding, then rolling sideways
        start = contacts[-1]
        for _ in range(3):
            targets[:, :2] += slide
            q = track.track(q, targets, weights, start=q)  # each frame from the last solution, as the runtime
            gap, contact = _gap_and_contact(hand, q)
            assert gap[0] < 0.002  # the pair stays closed
        travel = contact[0] - start
        assert travel @ slide / (np.linalg.norm(travel) * np.linalg.norm(slide)) > 0.8  # and moves with it
        contacts.append(contact[0])


def test_one_finger_moving_moves_the_tracked_contact_its_way(setup):
    hand = setup[0]
    track = _tracker(setup)
    q, targets = _closed_pinch(setup)
    weights = np.zeros((2, len(hand.fingers) - 1))
    weights[:, 0] = 1.0
    moved = np.repeat(targets, 2, 0)
    push = np.array([0.0, 0.003, 0.0])
    moved[1, 1] += push  # the index alone moves 3 mm
    out = track.track(np.repeat(q, 2, 0), moved, weights, start=np.repeat(q, 2, 0))
    gap, contact = _gap_and_contact(hand, out)
    shift = contact[1] - contact[0]
    assert gap.max() < 0.002
    assert shift @ push / np.linalg.norm(push) > 0.0005  # about half the finger's motion, its way
    assert shift @ push / (np.linalg.norm(shift) * np.linalg.norm(push)) > 0.7


def test_the_tracker_leaves_unpulled_frames_as_solved(setup):
    hand, solver, _ = setup
    track = _tracker(setup)
    q, targets = _closed_pinch(setup)
    targets[:, 1] += 0.02
    np.testing.assert_array_equal(track.track(q, targets, np.zeros((1, len(hand.fingers) - 1))), q)
    half = np.zeros((1, len(hand.fingers) - 1))
    half[0, 0] = 1e-3  # barely pulled: follows the targets, the pair stays apart
    gap, _ = _gap_and_contact(hand, track.track(solver.solve(targets), targets, half))
    assert gap[0] > 0.01


def test_the_pulled_fingers_step_onto_their_refined_targets_by_their_pull(setup):
    hand, solver, _ = setup
    follow = _tracker(setup)
    _, targets = _closed_pinch(setup)
    targets = targets + np.array([0.0, 0.0, 0.002])  # a refined target between the table's samples
    q = solver.solve(targets)

    def missed(joints: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(hand.fingertips(joints))[0] - targets[0], axis=-1)

    weights = np.zeros((1, len(hand.fingers) - 1))
    np.testing.assert_array_equal(follow.follow(q, targets, weights), q)  # nothing pulled: as solved
    weights[0, 0] = 1.0
    stepped = follow.follow(q, targets, weights)
    assert (missed(stepped)[:2] < 0.5 * missed(q)[:2]).all()  # thumb and index onto their targets
    others = np.setdiff1d(np.arange(hand.dof), np.concatenate([solver.own[0], solver.own[1]]))
    np.testing.assert_array_equal(stepped[:, others], q[:, others])
    beyond = q.copy()
    beyond[:, others] = solver.q_high[others] + 0.1  # other fingers outside the table's range are not clipped
    np.testing.assert_array_equal(follow.follow(beyond, targets, weights)[:, others], beyond[:, others])
    weights[0, 0] = 0.5
    halfway = follow.follow(q, targets, weights)
    np.testing.assert_allclose(halfway - q, 0.5 * (stepped - q), atol=1e-12)
    np.testing.assert_array_equal(_tracker(setup, ik_steps=0).follow(q, targets, weights), q)


def test_a_held_open_finger_solved_inside_its_floor_steps_back_out(setup):
    hand, solver, _ = setup
    q, tips = _closed_pinch(setup)  # the solver landed a held thumb-index pair closed
    gaps = np.full((1, len(hand.fingers) - 1), 0.01)
    gaps[0, 0] = 0.06  # the glove reads the thumb and index open, the others touching it
    keep = _tracker(setup, hold_open_m=0.012, ik_steps=2)
    targets = hold_open(tips, gaps, keep.config)
    out = keep.keep_open(q, targets, gaps)
    assert _gap_and_contact(hand, q)[0][0] < 0.005 and _gap_and_contact(hand, out)[0][0] > 0.0115
    others = np.setdiff1d(np.arange(hand.dof), solver.own[1])
    np.testing.assert_array_equal(out[:, others], q[:, others])  # the index alone moves, as its target did
    gaps[0, 0] = 0.01  # the glove reads the pair pinching: the closed pair stays
    np.testing.assert_array_equal(keep.keep_open(q, hold_open(tips, gaps, keep.config), gaps), q)
    np.testing.assert_array_equal(_tracker(setup, hold_open_m=0.0).keep_open(q, tips, np.full_like(gaps, 0.06)), q)


def test_entering_and_leaving_a_tracked_pinch_moves_the_joints_in_bounded_steps():
    from tests.retarget._fixtures import human_frames, untrained_retargeter

    r, _ = untrained_retargeter()
    r.contact_mode = "track"
    frame = _pinching(human_frames(1, seed=4))[0]
    joints = []
    r.reset()
    for logit in [-20.0] * 2 + [20.0] * 12 + [-20.0] * 40:
        _confident(r, logit)
        joints.append(r.retarget(frame))
    joints = np.stack(joints)
    jump = np.abs(joints[13] - joints[0]).max()  # what closing the pair at once would be
    assert jump > 0.05
    steps = np.abs(np.diff(joints, axis=0)).max(-1)
    # entering and leaving take several frames (the tracker, engaging at `track_from` = 0.5, closes in one frame
    # what the half-pulled targets leave open: about half of the closure, plus one weight step)
    assert steps.max() <= 3 / 4 * jump and (steps > 0.01).sum() >= 4
    np.testing.assert_allclose(joints[-1], joints[0], atol=1e-9)  # left: the solver's answer again
