"""The shared local-frame rule: orthonormal, palmar e3, rotation-equivariant, safe when straight."""

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.frames import frames_from_keypoints, local_frames

PALM = np.array([1.0, 0.0, 0.0])


def _finger(bend_deg: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Previous joint at the origin, last joint 3 cm up +z, tip bent by `bend_deg` toward +x (palm)."""
    prev = np.zeros(3)
    last = np.array([0.0, 0.0, 0.03])
    a = np.deg2rad(bend_deg)
    tip = last + 0.02 * np.array([np.sin(a), 0.0, np.cos(a)])
    return tip, last, prev


def test_frames_are_rotations_with_distal_e1():
    for bend in (-20.0, -5.0, 0.0, 3.0, 30.0, 80.0):
        tip, last, prev = _finger(bend)
        r = local_frames(tip, last, prev, PALM)
        np.testing.assert_allclose(r.T @ r, np.eye(3), atol=1e-9)
        assert np.linalg.det(r) > 0.999
        np.testing.assert_allclose(r[:, 0], (tip - last) / np.linalg.norm(tip - last), atol=1e-9)


def test_e3_points_palmar_for_bent_straight_and_hyperextended_fingers():
    for bend in (-20.0, -8.0, -5.0, 0.0, 5.0, 45.0):
        tip, last, prev = _finger(bend)
        e3 = local_frames(tip, last, prev, PALM)[:, 2]
        assert e3 @ PALM > 0.5, f"e3 not palmar at bend {bend} deg: {e3}"
    # Curled 90 degrees, the distal pad faces the wrist.
    tip, last, prev = _finger(90.0)
    np.testing.assert_allclose(local_frames(tip, last, prev, PALM)[:, 2], [0.0, 0.0, -1.0], atol=1e-9)


def test_frames_rotate_with_the_hand():
    tip, last, prev = _finger(25.0)
    rot = Rotation.from_euler("y", 70, degrees=True).as_matrix()
    r0 = local_frames(tip, last, prev, PALM)
    r1 = local_frames(rot @ tip, rot @ last, rot @ prev, rot @ PALM)
    np.testing.assert_allclose(r1, rot @ r0, atol=1e-9)


def test_keypoint_frames_batched_shape():
    rng = np.random.default_rng(0)
    kp = rng.normal(scale=0.05, size=(7, 21, 3))
    assert frames_from_keypoints(kp).shape == (7, 5, 3, 3)
