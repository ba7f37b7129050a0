"""`--teleop.side`: a left glove's frames mirrored into the convention, the other hand's frames refused, and
the side checked against the hand and the artifact before anything is built."""

import json
import logging

import numpy as np
import pytest

from lerobot_anydexrt.errors import SideError
from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManusConfig
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove import GloveFrame
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sided import SidedGlove
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import SimGlove

from .test_teleop import ScriptedGlove

LOG = logging.getLogger("test")
TIPS = np.array([[0.02, 0.06, 0.1], [0.0, 0.03, 0.17], [0.0, 0.0, 0.18], [0.0, -0.02, 0.17], [0.0, -0.04, 0.15]])


def one_frame(frame):
    source = ScriptedGlove()
    source.frame = frame
    return source


def test_a_left_glove_is_mirrored_into_the_right_hand_convention():
    glove = SidedGlove(
        one_frame(GloveFrame(0.0, 0.0, 1, TIPS * [1, -1, 1], side="left")), "left", FaultLog(LOG, "test")
    )
    np.testing.assert_allclose(glove.latest().fingertips, TIPS)
    right = SidedGlove(one_frame(GloveFrame(0.0, 0.0, 1, TIPS, side="right")), "right", FaultLog(LOG, "test"))
    np.testing.assert_allclose(right.latest().fingertips, TIPS)


def test_frames_of_the_other_hand_are_refused_and_counted():
    faults = FaultLog(LOG, "test")
    glove = SidedGlove(one_frame(GloveFrame(0.0, 0.0, 1, TIPS, side="right")), "left", faults)
    assert glove.latest() is None and glove.latest() is None
    assert faults.count("glove.side") == 1  # once per frame, not per poll


def test_the_left_sim_glove_streams_the_mirror_image_of_the_right_one():
    right, left = SimGlove(seed=0), SimGlove(seed=0, side="left")
    np.testing.assert_allclose(left.points_at(30), right.points_at(30) * [1, -1, 1])


def test_a_hand_of_the_other_side_is_refused_by_the_config():
    with pytest.raises(SideError, match=r"--teleop.side is right, hand wuji_left is left"):
        AnyDexRTManusConfig(hand="wuji_left", side="right")
    assert AnyDexRTManusConfig(side="left").hand_name == "wuji_left"


def test_an_artifact_of_the_other_side_is_refused_by_the_config(tmp_path):
    from lerobot_anydexrt.retarget.artifact import FORMAT, FORMAT_VERSION, MANIFEST_FILE

    manifest = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "hand": {"name": "wuji", "side": "right"},
        "normalization": {},
        "solver": {},
        "weights_sha256": "",
    }
    (tmp_path / MANIFEST_FILE).write_text(json.dumps(manifest))
    with pytest.raises(SideError, match=f"--teleop.side is left, the artifact {tmp_path} is right"):
        AnyDexRTManusConfig(side="left", artifact=tmp_path)
    assert AnyDexRTManusConfig(side="right", artifact=tmp_path).artifact == tmp_path
