import numpy as np
import pytest
import torch

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.normalization import Normalizer, bounding_box


def _cloud(seed=0, n=500, f=5):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, f, 3)) * np.array([0.03, 0.01, 0.05]) + rng.normal(size=(1, f, 3)) * 0.05


def _rotation_y(deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def test_largest_principal_range_spans_unit_interval_without_distortion():
    pts = _cloud()
    norm = Normalizer.fit(pts)
    out = norm.normalize(pts)
    np.testing.assert_allclose(bounding_box(out)[1].max(-1), 2.0, atol=1e-12)
    # the box along the principal axes is centred: its corners lie within the unit cube turned with the cloud
    assert np.abs(out).max() <= np.sqrt(3.0) + 1e-12
    # one scale per finger: every distance within a finger shrinks by the same factor (no distortion)
    raw_d = np.linalg.norm(pts[1:] - pts[:-1], axis=-1)
    out_d = np.linalg.norm(out[1:] - out[:-1], axis=-1)
    np.testing.assert_allclose(out_d, raw_d / norm.scale, rtol=1e-10)


@pytest.mark.parametrize("deg", [-90.0, -45.0, 30.0, 45.0])
def test_rotated_cloud_gets_the_same_scale_and_the_rotated_centre(deg):
    # A glove frame turned against the robot must not change the map's statistics (issue 3's rotation bar).
    pts = _cloud(5)
    rot = _rotation_y(deg)
    norm, turned = Normalizer.fit(pts), Normalizer.fit(pts @ rot.T)
    np.testing.assert_allclose(turned.scale, norm.scale, rtol=1e-9)
    np.testing.assert_allclose(turned.center, norm.center @ rot.T, atol=1e-12)
    np.testing.assert_allclose(turned.normalize(pts @ rot.T), norm.normalize(pts) @ rot.T, atol=1e-9)


def test_round_trip_numpy_and_torch():
    pts = _cloud(1)
    norm = Normalizer.fit(pts)
    np.testing.assert_allclose(norm.denormalize(norm.normalize(pts)), pts, atol=1e-12)
    t = torch.as_tensor(pts, dtype=torch.float32)
    out = norm.normalize(t)
    assert isinstance(out, torch.Tensor) and out.dtype == torch.float32
    torch.testing.assert_close(norm.denormalize(out), t, atol=1e-6, rtol=1e-6)
    np.testing.assert_allclose(out.numpy(), norm.normalize(pts), atol=1e-5)


def test_zero_range_axis_is_safe():
    pts = _cloud(2)
    pts[:, 2, 1] = 0.02  # the middle finger moves in a plane (Inspire-like)
    norm = Normalizer.fit(pts)
    out = norm.normalize(pts)
    assert np.all(np.isfinite(out))
    np.testing.assert_allclose(out[:, 2, 1], 0.0, atol=1e-12)


def test_degenerate_finger_and_bad_input_raise():
    pts = _cloud(3)
    pts[:, 4] = 0.1
    with pytest.raises(AnyDexRTError, match="pinky"):
        Normalizer.fit(pts, names=("thumb", "index", "middle", "ring", "pinky"))
    with pytest.raises(AnyDexRTError):
        Normalizer.fit(np.full((4, 5, 3), np.nan))
    with pytest.raises(AnyDexRTError):
        Normalizer.fit(np.zeros((4, 3)))
    with pytest.raises(AnyDexRTError):
        Normalizer.fit(_cloud()).normalize(np.zeros((2, 4, 3)))


def test_dict_round_trip_is_plain_json():
    import json

    norm = Normalizer.fit(_cloud(4))
    data = json.loads(json.dumps(norm.to_dict()))
    back = Normalizer.from_dict(data)
    np.testing.assert_array_equal(back.center, norm.center)
    np.testing.assert_array_equal(back.scale, norm.scale)
    with pytest.raises(AnyDexRTError):
        Normalizer.from_dict({"center": [[0, 0, 0]], "scale": [-1.0]})
    with pytest.raises(AnyDexRTError):
        Normalizer.from_dict({"centre": []})


def test_bounding_box_of_a_turned_cuboid_is_the_cuboid():
    # a regular grid filling the cuboid, so its principal axes are exactly the cuboid's edges
    sides = np.array([0.06, 0.02, 0.01])
    grid = np.array(np.meshgrid(*[np.linspace(-0.5, 0.5, 5)] * 3, indexing="ij")).reshape(3, -1).T * sides
    cloud = grid @ _rotation_y(35.0).T + np.array([0.01, -0.02, 0.1])
    center, ranges = bounding_box(cloud[:, None])
    np.testing.assert_allclose(center[0], [0.01, -0.02, 0.1], atol=1e-12)
    np.testing.assert_allclose(np.sort(ranges[0]), np.sort(sides), atol=1e-12)
