"""C-space coverage on a toy workspace: a 4 cm cube of fingertip samples, 5 mm voxels, 1 cm radius."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.metrics import workspace_coverage


@pytest.fixture
def cube():
    """20k fingertip samples per finger filling [0, 4 cm)^3: 8 x 8 x 8 occupied voxels."""
    return np.random.default_rng(0).uniform(0.0, 0.04, size=(20_000, 3, 3))


def _grid(x_max):
    axis = np.arange(0.0, 0.04, 0.001)
    return np.stack(np.meshgrid(axis[axis < x_max], axis, axis, indexing="ij"), axis=-1).reshape(-1, 3)


def test_full_half_and_no_coverage(cube):
    full, half = _grid(0.04), _grid(0.02)
    n = len(half)
    whole = full[np.linspace(0, len(full) - 1, n).astype(int)]
    mapped = np.stack([whole, half, np.full((n, 3), 1.0)], axis=1)  # finger 0 all, 1 half, 2 far away
    result = workspace_coverage(cube, mapped)
    np.testing.assert_array_equal(result.n_voxels, 512)
    # Half the cube (x < 2 cm) reaches voxel centres up to x = 2.75 cm within 1 cm: 6 of 8 slabs.
    np.testing.assert_allclose(result.per_finger, [1.0, 0.75, 0.0])
    assert result.coverage == pytest.approx(1.75 / 3)
    assert result.fingers == ("thumb", "index", "middle")


def test_radius_controls_reach(cube):
    half = np.repeat(_grid(0.02)[:, None], 3, axis=1)
    assert workspace_coverage(cube, half, radius=0.003).per_finger[0] == pytest.approx(0.5)


def test_coverage_rejects_thin_workspaces_and_mismatched_fingers(cube):
    with pytest.raises(AnyDexRTError, match="20000"):
        workspace_coverage(cube[:1000], cube[:10])
    with pytest.raises(AnyDexRTError, match="shape"):
        workspace_coverage(cube, cube[:10, :2])
    with pytest.raises(AnyDexRTError, match="positive"):
        workspace_coverage(cube, cube[:10], voxel=0.0)
