"""Self-tests of GMC / LMC (notes/evaluation.md) and the frame-to-frame and on-manifold variants."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.metrics import frame_to_frame_consistency, human_motion_directions, motion_consistency


def test_identity_scores_100(human, linear_response):
    result = motion_consistency(linear_response(), *human)
    assert result.gmc == pytest.approx(100.0) and result.lmc == pytest.approx(100.0)
    assert result.fingers == FINGERS
    np.testing.assert_allclose(result.per_finger_lmc, 100.0)
    np.testing.assert_array_equal(result.zero_response, 0.0)
    np.testing.assert_array_equal(result.n, 300 * 4)


def test_uniform_scaling_scores_100(human, linear_response):
    result = motion_consistency(linear_response(A=1.7 * np.eye(3)), *human)
    assert result.gmc == pytest.approx(100.0) and result.lmc == pytest.approx(100.0)


def test_reversed_motion_scores_minus_100(human, linear_response):
    result = motion_consistency(linear_response(A=-np.eye(3)), *human)
    assert result.gmc == pytest.approx(-100.0) and result.lmc == pytest.approx(-100.0)


def test_global_rotation_drops_gmc_but_not_lmc_when_frames_rotate_along(human, linear_response):
    R = Rotation.from_rotvec([0.0, 0.0, np.pi / 2]).as_matrix()
    rotated = motion_consistency(linear_response(A=R, R_frames=R), *human)
    # For uniform random d: E[cos(d, R d)] = cos(theta) + (1 - cos(theta)) / 3 = 1/3 at 90 degrees.
    assert rotated.gmc == pytest.approx(100.0 / 3.0, abs=2.0)
    assert rotated.lmc == pytest.approx(100.0)
    # Frames that do not rotate along are caught by LMC too.
    assert motion_consistency(linear_response(A=R), *human).lmc < 50.0


def test_zero_response_counts_as_cosine_zero_and_is_reported(human, linear_response):
    def frozen_thumb(x, tips):
        tips[:, 0] = 0.05 + 1e-6 * x[:, 0]  # moves ~5e-9 m under a 5 mm perturbation: below the threshold
        return tips

    result = motion_consistency(linear_response(tip_fn=frozen_thumb), *human)
    np.testing.assert_allclose(result.zero_response, [1, 0, 0, 0, 0])
    np.testing.assert_allclose(result.per_finger_gmc, [0, 100, 100, 100, 100])
    assert result.gmc == pytest.approx(80.0) and result.lmc == pytest.approx(80.0)


def test_scores_are_averaged_per_finger_then_over_fingers(human, linear_response):
    def reversed_middle(x, tips):
        tips[:, 2] *= -1
        return tips

    result = motion_consistency(linear_response(tip_fn=reversed_middle), *human)
    np.testing.assert_allclose(result.per_finger_gmc, [100, 100, -100, 100, 100])
    assert result.gmc == pytest.approx(60.0)
    assert result.summary()["per_finger"]["middle"]["lmc"] == pytest.approx(-100.0)


def test_perturbation_moves_only_its_own_finger(human, linear_response):
    # Robot finger j follows human finger j+1: perturbing human finger j must leave robot finger j still.
    result = motion_consistency(linear_response(tip_fn=lambda x, tips: np.roll(x, -1, axis=1)), *human)
    np.testing.assert_array_equal(result.zero_response, 1.0)
    assert result.gmc == 0.0 and result.lmc == 0.0


def test_four_finger_hand_scores_only_the_first_four_human_fingers(human, linear_response):
    rows = []
    inner = linear_response(n_fingers=4)

    def respond(x, state, with_frames):
        rows.append(len(x))
        return inner(x, state, with_frames)

    result = motion_consistency(respond, *human, n_dirs=3)
    assert result.fingers == FINGERS[:4]
    assert result.gmc == pytest.approx(100.0) and result.lmc == pytest.approx(100.0)
    assert sum(rows) == 300 * (1 + 4 * 3)  # the base batch, then 4 fingers x 3 directions per sample


def test_eps_sensitivity_shows_a_dead_zone(human, linear_response):
    quantised = linear_response(tip_fn=lambda x, tips: np.round(tips / 0.004) * 0.004)
    small = motion_consistency(quantised, *human, eps=0.001)
    large = motion_consistency(quantised, *human, eps=0.01)
    assert small.zero_response.mean() > 0.5 > large.zero_response.mean()
    assert small.gmc < large.gmc and small.eps == 0.001


def test_random_directions_are_seeded(human, linear_response):
    quantised = linear_response(tip_fn=lambda x, tips: np.round(tips / 0.004) * 0.004)
    a, b = (motion_consistency(quantised, *human, seed=3) for _ in range(2))
    c = motion_consistency(quantised, *human, seed=4)
    assert a.gmc == b.gmc and a.gmc != c.gmc


def _one_dof(axis):
    """A 1-DoF finger: the tip only moves along `axis`, like an under-actuated robot finger."""
    u = np.asarray(axis, float) / np.linalg.norm(axis)
    return lambda x, tips: (tips @ u)[..., None] * u


def test_on_manifold_directions_lift_a_one_dof_finger(human, linear_response):
    respond = linear_response(tip_fn=_one_dof([1.0, 1.0, 0.0]))
    # Random 3-D directions: E|cos| = 1/2 for a tip constrained to a line.
    assert motion_consistency(respond, *human, n_dirs=8).gmc == pytest.approx(50.0, abs=3.0)
    along = motion_consistency(respond, *human, directions=np.array([[2.0, 2.0, 0.0]]))
    assert along.gmc == pytest.approx(100.0) and along.n[0] == 300


def test_human_motion_directions_follow_nearby_recorded_motion():
    # Each finger sweeps +x along y = 0, then +y along x = 0.3 (far apart).
    s = np.linspace(0.0, 0.1, 50)
    sweep_x = np.stack([s, 0 * s, 0 * s], axis=-1)
    sweep_y = np.stack([0 * s + 0.3, s, 0 * s], axis=-1)
    trajectory = np.repeat(np.concatenate([sweep_x, sweep_y])[:, None], 5, axis=1)
    episodes = np.repeat([0, 1], 50)
    points = np.repeat(np.array([[[0.05, 0.001, 0.0]], [[0.3, 0.05, 0.0]]]), 5, axis=1)
    d = human_motion_directions(points, trajectory, n_dirs=3, episodes=episodes)
    assert d.shape == (2, 5, 3, 3)
    np.testing.assert_allclose(d[0], np.broadcast_to([1.0, 0.0, 0.0], (5, 3, 3)), atol=1e-12)
    np.testing.assert_allclose(d[1], np.broadcast_to([0.0, 1.0, 0.0], (5, 3, 3)), atol=1e-12)


def test_human_motion_directions_need_enough_motion():
    still = np.zeros((10, 5, 3))
    with pytest.raises(AnyDexRTError, match="thumb motions"):
        human_motion_directions(still[:2], still, n_dirs=2)


def _trajectory(frame_field, n=200):
    t = np.linspace(0.0, 2 * np.pi, n)[:, None, None]
    phase = np.arange(5)[None, :, None]
    tips = 0.05 * np.concatenate([np.cos(t + phase), np.sin(2 * t + phase), np.sin(t - phase)], axis=-1)
    return tips, frame_field(tips)


def test_frame_to_frame_identity_and_reversal(linear_response, frame_field):
    tips, frames = _trajectory(frame_field)
    ident = frame_to_frame_consistency(linear_response(), tips, frames)
    assert ident.gmc == pytest.approx(100.0) and ident.lmc == pytest.approx(100.0) and ident.eps is None
    assert frame_to_frame_consistency(linear_response(A=-np.eye(3)), tips, frames).lmc == pytest.approx(-100.0)


def test_frame_to_frame_skips_still_frames_and_episode_boundaries(linear_response, frame_field):
    tips, frames = _trajectory(frame_field, 100)
    tips, frames = np.repeat(tips, 2, axis=0), np.repeat(frames, 2, axis=0)  # every frame duplicated
    result = frame_to_frame_consistency(linear_response(), tips, frames, episodes=np.repeat([0, 1], 100))
    assert result.gmc == pytest.approx(100.0)  # duplicates would otherwise be zero responses
    np.testing.assert_array_equal(result.n, 98)  # 99 moving pairs, one across the boundary


def test_frame_to_frame_weights_fingers_equally(linear_response, frame_field):
    tips, frames = _trajectory(frame_field)
    tips[:, 1] = tips[0, 1]
    tips[50:55, 1] += 0.01 * np.arange(1, 6)[:, None]  # the index moves in only a few pairs
    frames = frame_field(tips)

    def reversed_index(x, t):
        t[:, 1] *= -1
        return t

    result = frame_to_frame_consistency(linear_response(tip_fn=reversed_index), tips, frames)
    assert result.n[1] < 10 < result.n[0]
    assert result.gmc == pytest.approx(60.0)


def test_frame_to_frame_rejects_a_finger_that_never_moves(linear_response, frame_field):
    tips, frames = _trajectory(frame_field)
    tips[:, 3] = tips[0, 3]
    with pytest.raises(AnyDexRTError, match="ring"):
        frame_to_frame_consistency(linear_response(), tips, frame_field(tips))


def test_bad_inputs_are_rejected_with_one_sentence(human, linear_response):
    tips, frames = human
    respond = linear_response()
    nan_tips = tips.copy()
    nan_tips[3, 2, 1] = np.nan
    cases = [
        (dict(human_tips=tips[:, :4]), "shape"),
        (dict(human_tips=nan_tips), "NaN"),
        (dict(human_frames=frames[:10]), "shape"),
        (dict(human_frames=2.0 * frames), "rotation"),
        (dict(human_frames=-frames), "rotation"),  # reflections are not frames
        (dict(eps=0.0), "eps"),
        (dict(directions="sideways"), "directions"),
        (dict(directions=np.zeros((2, 3))), "zero vector"),
        (dict(directions=np.ones((2, 4))), "shape"),
        (dict(n_dirs=0), "n_dirs"),
    ]
    for kwargs, message in cases:
        args = dict(respond=respond, human_tips=tips, human_frames=frames) | kwargs
        with pytest.raises(AnyDexRTError, match=message):
            motion_consistency(**args)


def test_a_broken_response_is_rejected(human, linear_response):
    def nan_in_perturbed(x, tips):
        return tips if len(x) == 300 else tips * np.nan

    with pytest.raises(AnyDexRTError, match="NaN"):
        motion_consistency(linear_response(tip_fn=nan_in_perturbed), *human)
    with pytest.raises(AnyDexRTError, match="shape"):
        motion_consistency(linear_response(tip_fn=lambda x, tips: tips[:, :, :2]), *human)
    with pytest.raises(AnyDexRTError, match="episodes"):
        frame_to_frame_consistency(linear_response(), *human, episodes=np.zeros(5))
