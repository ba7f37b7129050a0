"""Plausibility of a glove frame: every real or simulated hand passes, valid-CRC garbage does not."""

from pathlib import Path

import numpy as np
import pytest

from lerobot_anydexrt.frames import MEDIAPIPE_TIPS
from lerobot_anydexrt.human.glove import PRESETS, SimulatedGlove
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.human.operator import exploration_poses, operators, uniform_poses
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.plausibility import implausible

REAL = Path("/work/shared/human/mediapipe_video_right.npz")
TIPS = list(MEDIAPIPE_TIPS)


@pytest.mark.parametrize("preset", PRESETS)
def test_simulated_operators_through_every_glove_pass(preset):
    rng = np.random.default_rng(0)
    for op in operators(4, seed=5):
        kp = SimulatedGlove(op, preset, seed=2).keypoints(
            np.concatenate([uniform_poses(op, 100, rng), exploration_poses(op, 100, rng)])
        )
        palm = operator_palm_length(kp)
        for frame in kp:
            assert implausible(frame, palm) is None and implausible(frame, None) is None
            assert implausible(frame[TIPS], palm) is None


@pytest.mark.skipif(not REAL.is_file(), reason="shared test data not present")
def test_real_video_keypoints_pass():
    kp = np.load(REAL)["keypoints"]
    palm = operator_palm_length(kp)
    assert all(implausible(frame, palm) is None and implausible(frame[TIPS], palm) is None for frame in kp)


@pytest.mark.parametrize("n", [21, 5])
def test_garbage_with_a_valid_crc_is_not_a_hand(n):
    rng = np.random.default_rng(1)
    garbage = [np.zeros((n, 3)), np.full((n, 3), 0.44), np.full((n, 3), -0.44)]
    garbage += list(rng.uniform(-0.44, 0.44, (2000, n, 3)))
    for palm in (0.09, None) if n == 21 else (0.09,):
        assert all(implausible(frame, palm) is not None for frame in garbage)


def test_a_hand_of_another_size_than_the_calibrated_one_is_refused():
    op = operators(1, seed=0)[0]
    kp = op.skeleton.forward(op.skeleton.neutral_q())
    palm = operator_palm_length(kp[None])
    assert implausible(kp, palm) is None
    assert "palm" in implausible(kp * 2.0, palm)
    assert implausible(kp[TIPS] * 3.0, palm) is not None
    shifted = kp + [0.0, 0.0, 0.05]  # not in the wrist frame
    assert "origin" in implausible(shifted, palm)
