"""Capture windows refuse NaN, frozen and moving gloves; exploration refuses too few samples."""

import numpy as np
import pytest

from lerobot_anydexrt.calibration.capture import CaptureRejected, capture_still
from lerobot_anydexrt.calibration.explore import explore_finger
from lerobot_anydexrt.calibration.settings import CaptureSettings, ExploreSettings
from lerobot_anydexrt.calibration.sim import PosingGlove, VirtualClock
from lerobot_anydexrt.human.pinch import far_poses, pinch_poses
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import sim_glove_session
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.ticked import TickedGlove

SETTINGS = CaptureSettings(window_s=0.3)


class FixedGlove(TickedGlove):
    """Frames from a function of the tick."""

    def __init__(self, points_at, clock):
        super().__init__(100.0, clock)
        self._points_at = points_at

    def points_at(self, tick):
        return self._points_at(tick)


@pytest.fixture
def posed():
    clock = VirtualClock()
    glove = PosingGlove(sim_glove_session("manus", 0), 100.0, clock, seed=0)
    op = glove.operator
    glove.start()
    glove.perform(op.skeleton.neutral_q())
    clock.sleep(1.0)
    return glove, clock, op


def test_still_pose_is_captured(posed):
    glove, clock, _ = posed
    window = capture_still(glove, clock, clock.sleep, SETTINGS)
    assert window.fingertips.shape[1:] == (5, 3) and len(window.fingertips) >= 25
    assert (
        window.keypoints is not None
        and 0 < window.motion_m(SETTINGS.smooth_frames(len(window.fingertips))) < SETTINGS.max_motion_m
    )


def test_held_poses_through_a_manus_glove_are_captured_despite_its_frame_noise():
    """The glove's per-frame noise alone moves raw fingertips by more than the tolerance; held poses must pass."""
    clock = VirtualClock()
    glove = PosingGlove(sim_glove_session("manus", 0), 100.0, clock, seed=0)
    glove.start()
    settings, rng, raw = CaptureSettings(), np.random.default_rng(0), []
    for pose in [*pinch_poses(glove.operator, 5, rng), *far_poses(glove.operator, 5, rng)]:
        glove.perform(pose)
        clock.sleep(0.8)
        raw.append(capture_still(glove, clock, clock.sleep, settings).motion_m())
    assert max(raw) > settings.max_motion_m


def test_moving_hand_is_refused(posed):
    glove, clock, _ = posed
    glove.explore(1)
    with pytest.raises(CaptureRejected, match="hold the pose still") as info:
        capture_still(glove, clock, clock.sleep, SETTINGS)
    assert info.value.kind == "moving"


def test_nan_frame_is_refused(posed):
    glove, clock, op = posed
    good = op.skeleton.forward(op.skeleton.neutral_q())
    bad = FixedGlove(lambda t: good * np.nan if t == 5 else good + 1e-4 * np.sin(t), clock)
    bad.start()
    with pytest.raises(CaptureRejected, match="NaN") as info:
        capture_still(bad, clock, clock.sleep, SETTINGS)
    assert info.value.kind == "invalid"


def test_frozen_glove_is_refused(posed):
    _, clock, op = posed
    frozen = op.skeleton.forward(op.skeleton.neutral_q())
    repeating = FixedGlove(lambda t: frozen, clock)
    repeating.start()
    with pytest.raises(CaptureRejected, match="frozen") as info:
        capture_still(repeating, clock, clock.sleep, SETTINGS)
    assert info.value.kind == "frozen"
    stalled = FixedGlove(lambda t: frozen + 1e-4 * t if t < 3 else None, clock)  # stops after 3 frames
    stalled.start()
    with pytest.raises(CaptureRejected, match="no new frame"):
        capture_still(stalled, clock, clock.sleep, SETTINGS)


def test_exploration_needs_enough_samples_per_finger(posed):
    glove, clock, _ = posed
    glove.explore(2)
    window = explore_finger(
        glove, 2, clock, clock.sleep, ExploreSettings(min_samples=60, target_voxels=10), SETTINGS, progress=False
    )
    assert len(window.fingertips) >= 60 and np.ptp(window.fingertips[:, 2], axis=0).max() > 0.03
    glove.perform(glove.pose_at(clock()))  # the operator keeps the hand still instead
    clock.sleep(1.0)
    with pytest.raises(CaptureRejected, match="distinct samples of the index") as info:
        explore_finger(
            glove, 1, clock, clock.sleep, ExploreSettings(min_samples=60, max_seconds=2.0), SETTINGS, progress=False
        )
    assert info.value.kind == "few"


def test_flow_asks_again_after_a_nan_capture():
    from lerobot_anydexrt.calibration.flow import collect
    from lerobot_anydexrt.calibration.prompter import Step
    from lerobot_anydexrt.calibration.sim import SimPrompter

    class GlitchyGlove(PosingGlove):
        """NaN frames for the first 1.2 s (electromagnetic interference), then fine."""

        def points_at(self, tick):
            points = super().points_at(tick)
            return points * np.nan if tick < 120 else points

    clock = VirtualClock()
    glove = GlitchyGlove(sim_glove_session("manus", 0), 100.0, clock)
    glove.start()
    log = []
    prompter = SimPrompter(glove, clock, log=log.append)
    from .conftest import small_settings

    windows = collect([Step("open", None, "Open your hand.")], glove, prompter, clock, clock.sleep, small_settings())
    assert len(windows) == 1 and np.isfinite(windows[0].fingertips).all()
    assert len(log) == 1 and "NaN" in log[0]


def test_target_pictures_are_rendered_once(tmp_path):
    from lerobot_anydexrt.calibration.anchors import anchor_prompts
    from lerobot_anydexrt.hands import load_hand

    from .conftest import small_settings

    steps = anchor_prompts(load_hand("wuji"), small_settings(anchor_count=2), tmp_path, render=True)
    assert len(steps) == 5 * 2 * 2 and all(s.image is not None and s.image.stat().st_size > 5000 for s in steps)
    assert sum("wuji" in s.image.name for s in steps) == 2  # the thumb's bending poses show the robot thumb
    stamps = {s.image: s.image.stat().st_mtime_ns for s in steps}
    anchor_prompts(load_hand("wuji"), small_settings(anchor_count=2), tmp_path, render=True)
    assert {s.image: s.image.stat().st_mtime_ns for s in steps} == stamps
    ts = [s.t for s in steps if s.finger == "index" and s.anchor_kind == "bending"]
    assert ts == [0.0, 1.0]
