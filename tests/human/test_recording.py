"""Simulated recordings: the same inputs give the same data; samplers, rates and rotation are honoured."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.human.data import rotate_y
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.recording import SAMPLERS, TRAJECTORY_SAMPLERS, record

OP = SimulatedOperator.create(1)


def test_trajectory_recording_at_the_glove_rate():
    reading = record(OP, 1500, seed=3, rate_hz=90.0)
    data = reading.measured
    assert len(data) == 1500 and data.keypoints.shape == (1500, 21, 3)
    np.testing.assert_allclose(np.diff(data.timestamps), 1 / 90.0)
    assert data.meta["operator"] == 1 and data.meta["sampler"] == "trajectory" and data.meta["rate_hz"] == 90.0
    assert data.labels.any()  # the keyframes include held pinches
    again = record(OP, 1500, seed=3, rate_hz=90.0).measured
    np.testing.assert_array_equal(again.keypoints, data.keypoints)
    assert not np.allclose(record(OP, 1500, seed=4, rate_hz=90.0).measured.keypoints, data.keypoints)


@pytest.mark.parametrize("sampler", [s for s in SAMPLERS if s not in TRAJECTORY_SAMPLERS])
def test_independent_samplers(sampler):
    reading = record(OP, 60, sampler=sampler, glove="ideal")
    assert reading.measured.timestamps is None and len(reading.measured) == 60
    np.testing.assert_allclose(reading.measured.keypoints, OP.skeleton.forward(reading.q_true), atol=1e-6)
    if sampler == "pinch":
        assert reading.measured.labels.any(axis=1).sum() == 30


def test_rotation_is_applied_to_the_measurement():
    plain = record(OP, 200, sampler="synergy").measured
    turned = record(OP, 200, sampler="synergy", rotate_y_deg=45.0).measured
    np.testing.assert_allclose(turned.frames, rotate_y(plain, 45.0).frames, atol=1e-6)


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [
        ({"sampler": "random"}, "unknown sampler"),
        ({"glove": "cyber"}, "unknown glove preset"),
        ({"rate_hz": 0.0}, "glove rate"),
    ],
)
def test_bad_arguments_are_user_errors(kwargs, fragment):
    with pytest.raises(AnyDexRTError, match=fragment):
        record(OP, 10, **kwargs)
    with pytest.raises(AnyDexRTError, match="at least 1"):
        record(OP, 0)
