"""The dex-retargeting adaptor on one hand: generated config, joints by name, offline protocol."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("dex_retargeting")

from lerobot_anydexrt.baselines.optimization import (  # noqa: E402
    OptimizationRetargeter,
    optimizer_config,
    palm_link,
    scaling_factor,
)
from lerobot_anydexrt.errors import AnyDexRTError  # noqa: E402


@pytest.fixture(scope="module")
def inspire():
    from lerobot_anydexrt.hands import load_hand

    return load_hand("inspire")


def test_config_is_generated_from_the_hand(inspire):
    config = optimizer_config(inspire)
    assert config["type"] == "vector" and config["scaling_factor"] == 1.15
    assert config["low_pass_alpha"] == 1.0 and config["normal_delta"] == 0.0
    assert config["target_origin_link_names"] == [palm_link(inspire)] * 5
    assert config["target_link_human_indices"] == [[0] * 5, [4, 8, 12, 16, 20]]
    assert sorted(config["target_joint_names"]) == sorted(inspire.joint_names)
    with pytest.raises(AnyDexRTError, match="optimizer"):
        optimizer_config(inspire, kind="nope")


def test_vector_optimizer_reaches_scaled_targets(inspire):
    rng = np.random.default_rng(0)
    q_true = rng.uniform(inspire.lower, inspire.upper, size=(4, inspire.dof))
    human = inspire.fingertips(q_true) / scaling_factor(inspire)  # a human hand that is the robot, scaled down
    peer = OptimizationRetargeter(inspire, "vector")
    q = peer.retarget(human)
    assert q.shape == (4, inspire.dof)
    assert np.median(np.linalg.norm(inspire.fingertips(q) - inspire.fingertips(q_true), axis=-1)) < 2e-3
    # offline protocol: rows are independent of their order (fixed initial guess per sample)
    np.testing.assert_allclose(peer.retarget(human[::-1])[::-1], q, atol=1e-6)
    # a warm start at the solution stays there
    np.testing.assert_allclose(peer.retarget(human, q_init=q), q, atol=1e-2)


def test_dexpilot_runs_behind_the_same_protocol(inspire):
    rng = np.random.default_rng(1)
    human = inspire.fingertips(rng.uniform(inspire.lower, inspire.upper, size=(2, inspire.dof))) / 1.15
    q = OptimizationRetargeter(inspire, "dexpilot").retarget(human)
    assert q.shape == (2, inspire.dof) and np.all(np.isfinite(q))
