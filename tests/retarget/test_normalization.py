import numpy as np
import pytest
import torch

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.normalization import Normalizer


def _cloud(seed=0, n=500, f=5):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, f, 3)) * np.array([0.03, 0.01, 0.05]) + rng.normal(size=(1, f, 3)) * 0.05


def test_largest_axis_spans_unit_interval_and_shape_is_kept():
    pts = _cloud()
    norm = Normalizer.fit(pts)
    out = norm.normalize(pts)
    ranges = out.max(0) - out.min(0)  # (F, 3)
    np.testing.assert_allclose(ranges.max(-1), 2.0, atol=1e-12)
    assert out.min() >= -1 - 1e-12 and out.max() <= 1 + 1e-12
    # one scale per finger: ratios of axis ranges are unchanged (no distortion)
    raw = pts.max(0) - pts.min(0)
    np.testing.assert_allclose(ranges / ranges[:, :1], raw / raw[:, :1], rtol=1e-10)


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
