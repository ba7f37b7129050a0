"""Synthetic hands for the metric self-tests, independent of the hand and method folders.

Human frames come from a smooth frame field over fingertip position (random-looking, but a function
of the tip), so a synthetic robot can return "the same" frames for the same input.
"""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation


def _frame_field(points: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) that vary smoothly with position (metres)."""
    flat = Rotation.from_rotvec(20.0 * points.reshape(-1, 3)).as_matrix()
    return flat.reshape(*points.shape[:-1], 3, 3)


@pytest.fixture
def frame_field():
    return _frame_field


@pytest.fixture
def human():
    """(tips (N, 5, 3), frames (N, 5, 3, 3)) of 300 random human samples."""
    rng = np.random.default_rng(7)
    tips = rng.uniform(-0.1, 0.1, size=(300, 5, 3))
    return tips, _frame_field(tips)


@pytest.fixture
def linear_response():
    """Factory of responses tips = x_j A^T (+ optional per-finger override), frames = R_frames T_H(x_j)."""

    def make(A=None, R_frames=None, n_fingers=5, tip_fn=None):
        A = np.eye(3) if A is None else A
        R_frames = np.eye(3) if R_frames is None else R_frames

        def respond(x, state, with_frames):
            tips = x[:, :n_fingers] @ np.asarray(A).T
            if tip_fn is not None:
                tips = tip_fn(x, tips)
            frames = np.asarray(R_frames) @ _frame_field(x[:, :n_fingers]) if with_frames else None
            return tips, frames, state

        return respond

    return make
