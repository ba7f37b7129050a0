"""The pinch study's data protocol: which frames are validation, which are test, which train the real artifact."""

import dataclasses

import numpy as np
import pytest

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.human.data import load_human


@pytest.fixture(scope="module")
def real_path():
    path = pinch_study.shared_real_recording()
    if path is None:
        pytest.skip("the shared real recording is not beside the hand assets")
    return path


def test_the_real_recording_trains_on_its_first_half_and_is_scored_on_the_second_only(real_path):
    size = dataclasses.replace(pinch_study.StudySize.quick(), frames_per_operator=20)
    recording = load_human(real_path)
    data = pinch_study.datasets(size, train_palm_m=0.09, real=recording)
    assert [r.simulated for r in data["validation"]] == [True]
    assert [r.simulated for r in data["test"]] == [True, False]
    half = len(recording) // 2
    scored = data["test"][1]
    np.testing.assert_array_equal(scored.tips, recording.fingertips[half:])
    human, anchors = pinch_study.real_training_data(recording)
    np.testing.assert_array_equal(human.fingertips, recording.fingertips[:half])
    assert set(anchors.hand_tips) == {"lateral", "bending"}


def test_validation_and_test_operators_differ():
    size = dataclasses.replace(pinch_study.StudySize.quick(), frames_per_operator=20)
    data = pinch_study.datasets(size, train_palm_m=0.09, real=None)
    validation, test = data["validation"][0], data["test"][0]
    assert validation.name == "sim operators 1-4" and test.name == "sim operators 5-7"
    assert len(validation.tips) == 4 * 20 and len(test.tips) == 3 * 20
    assert not np.allclose(validation.tips[:20], test.tips[:20])
