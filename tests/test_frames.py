"""The shared local-frame rule: orthonormal, e1 distal, e3 on the bending side without flips, and
rotation-equivariant (what makes LMC calibration-free)."""

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.frames import frames_from_keypoints, local_frames

PALM = np.array([1.0, 0.0, 0.0])


def _finger(bend_deg: float) -> tuple[np.ndarray, ...]:
    """A digit along +z (base, previous, last joint, tip) whose last two joints each bend by `bend_deg`
    toward the palm (+x); negative bends hyperextend."""
    a = np.deg2rad(bend_deg)
    base, prev = np.zeros(3), np.array([0.0, 0.0, 0.045])
    last = prev + 0.025 * np.array([np.sin(a), 0.0, np.cos(a)])
    tip = last + 0.02 * np.array([np.sin(2 * a), 0.0, np.cos(2 * a)])
    return tip, last, prev, base


def _frame(bend_deg: float) -> np.ndarray:
    return local_frames(*_finger(bend_deg), PALM)


def test_frames_are_rotations_with_distal_e1():
    for bend in (-15.0, 0.0, 3.0, 30.0, 60.0, 85.0):
        tip, last, _, _ = _finger(bend)
        r = _frame(bend)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) > 0.999
        np.testing.assert_allclose(r[:, 0], (tip - last) / np.linalg.norm(tip - last), atol=1e-9)


def test_e3_is_palmar_for_straight_and_slightly_bent_digits():
    for bend in (-5.0, 0.0, 5.0, 15.0):
        assert _frame(bend)[:, 2] @ PALM > 0.5, f"e3 not palmar at bend {bend} deg"


def test_e3_faces_the_curl_and_never_flips_past_ninety_degrees():
    # Curled 2 x 45 degrees the distal pad faces the wrist (-z); e3 turns smoothly through the curl.
    np.testing.assert_allclose(_frame(45.0)[:, 2], [0.0, 0.0, -1.0], atol=1e-9)
    bends = np.linspace(0.0, 85.0, 60)
    e3 = np.stack([_frame(b)[:, 2] for b in bends])
    step = np.degrees(np.arccos(np.clip((e3[1:] * e3[:-1]).sum(-1), -1, 1)))
    assert step.max() < 10.0, f"e3 jumps by {step.max():.0f} deg between neighbouring bends"


def test_frames_rotate_with_the_hand():
    rot = Rotation.from_euler("y", 70, degrees=True).as_matrix()
    points = _finger(25.0)
    r0 = local_frames(*points, PALM)
    r1 = local_frames(*(rot @ p for p in points), rot @ PALM)
    np.testing.assert_allclose(r1, rot @ r0, atol=1e-9)


def test_keypoint_frames_batched_shape():
    rng = np.random.default_rng(0)
    kp = rng.normal(scale=0.05, size=(7, 21, 3))
    assert frames_from_keypoints(kp).shape == (7, 5, 3, 3)
