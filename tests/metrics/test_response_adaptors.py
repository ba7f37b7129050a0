"""The two scoring levels: end to end (FK of the solved joints) and mapper level (nearest-sample frames)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.metrics import end_to_end, mapper_level, motion_consistency, respond_tips


class PointHand:
    """A synthetic hand whose joints are its fingertip coordinates: q (N, 3F) -> tips (N, F, 3)."""

    def __init__(self, frame_field, fingers=FINGERS):
        self.fingers = fingers
        self._frame_field = frame_field

    def forward(self, q):
        tips = q.reshape(len(q), len(self.fingers), 3)
        return tips, self._frame_field(tips)


def test_end_to_end_warm_starts_each_perturbed_solve_from_its_sample(human, frame_field):
    calls = []

    def retarget(x, q_init):
        calls.append(q_init)
        q = x[:, :4].reshape(len(x), 12)
        return q if q_init is None else q + 0.0 * q_init  # uses the warm start's shape, ignores its value

    result = motion_consistency(end_to_end(retarget, PointHand(frame_field, FINGERS[:4])), *human, n_dirs=2)
    assert result.gmc == pytest.approx(100.0) and result.lmc == pytest.approx(100.0)
    base, perturbed = calls
    assert base is None
    base_q = human[0][:, :4].reshape(-1, 12)
    np.testing.assert_array_equal(perturbed, np.repeat(base_q, 4 * 2, axis=0))


def test_end_to_end_frame_to_frame_warm_starts_from_the_previous_frame(frame_field):
    from lerobot_anydexrt.metrics import frame_to_frame_consistency

    rng = np.random.default_rng(0)
    tips = np.cumsum(rng.normal(scale=0.002, size=(40, 5, 3)), axis=0)
    seen = []

    def retarget(x, q_init):
        seen.append(q_init)
        return x.reshape(len(x), 15)

    result = frame_to_frame_consistency(end_to_end(retarget, PointHand(frame_field)), tips, frame_field(tips))
    assert result.lmc == pytest.approx(100.0)
    np.testing.assert_array_equal(seen[1], tips[:-1].reshape(-1, 15))


class RowState:
    """A state object (not an array): one label per sample, with `len` and `take(rows)`."""

    def __init__(self, labels):
        self.labels = np.asarray(labels)

    def __len__(self):
        return len(self.labels)

    def take(self, rows):
        return RowState(self.labels[rows])


def test_end_to_end_gives_a_method_its_own_state_back_per_row(human, frame_field):
    calls = []

    def step(x, state):
        calls.append(state)
        return x[:, :4].reshape(len(x), 12), RowState(np.arange(len(x)))

    result = motion_consistency(end_to_end(step, PointHand(frame_field, FINGERS[:4])), *human, n_dirs=2)
    assert result.lmc == pytest.approx(100.0)
    base, perturbed = calls
    assert base is None
    np.testing.assert_array_equal(perturbed.labels, np.repeat(np.arange(len(human[0])), 4 * 2))


def test_end_to_end_rejects_misordered_fingers_and_broken_solutions(human, frame_field):
    with pytest.raises(AnyDexRTError, match="prefix"):
        end_to_end(lambda x, q: x, PointHand(frame_field, ("index", "thumb")))
    hand = PointHand(frame_field)
    with pytest.raises(AnyDexRTError, match="NaN"):
        motion_consistency(end_to_end(lambda x, q: np.full((len(x), 15), np.nan), hand), *human)
    with pytest.raises(AnyDexRTError, match="shape"):
        motion_consistency(end_to_end(lambda x, q: np.zeros((1, 15)), hand), *human)


def _robot_table(n=20_000, n_fingers=4, seed=1):
    rng = np.random.default_rng(seed)
    tips = rng.uniform(-0.1, 0.1, size=(n, n_fingers, 3))
    frames = Rotation.random(n * n_fingers, random_state=seed).as_matrix().reshape(n, n_fingers, 3, 3)
    return tips, frames


def test_mapper_level_takes_the_frame_of_the_nearest_robot_sample_of_each_finger(human):
    robot_tips, robot_frames = _robot_table()
    respond = mapper_level(lambda x: x[:, :4], robot_tips, robot_frames)
    x = human[0][:20]
    tips, frames, state = respond(x, None, True)
    assert state is None and tips.shape == (20, 4, 3)
    for j in range(4):
        nearest = np.argmin(np.linalg.norm(robot_tips[None, :, j] - x[:, None, j], axis=-1), axis=1)
        np.testing.assert_array_equal(frames[:, j], robot_frames[nearest, j])
    assert respond(x, None, False)[1] is None


def test_mapper_level_identity_over_a_dense_consistent_table_scores_near_100(human, frame_field):
    robot_tips = np.random.default_rng(2).uniform(-0.11, 0.11, size=(40_000, 5, 3))
    respond = mapper_level(lambda x: x, robot_tips, frame_field(robot_tips))
    result = motion_consistency(respond, *human)
    assert result.gmc == pytest.approx(100.0)
    assert 97.0 < result.lmc < 100.0  # nearest-sample frames are close to, not equal to, T_H(x)


def test_mapper_level_rejects_bad_tables_and_outputs(human):
    robot_tips, robot_frames = _robot_table(n=100)
    with pytest.raises(AnyDexRTError, match="robot_frames"):
        mapper_level(lambda x: x, robot_tips, robot_frames[:, :3])
    with pytest.raises(AnyDexRTError, match="rotation"):
        mapper_level(lambda x: x, robot_tips, robot_frames * 1.1)
    respond = mapper_level(lambda x: x, robot_tips, robot_frames)  # 5 mapped fingers for a 4-finger table
    with pytest.raises(AnyDexRTError, match="mapper's output"):
        respond_tips(respond, human[0])
