"""GeoRT baseline: layout, training behaviour of every loss term, limits, determinism and persistence.

A toy two-finger hand keeps these fast and independent of the URDF hand models: an index finger with
abduction and two flexion joints, a two-joint thumb that can reach it (so pinches are possible), a palm
joint shared by both fingers and a wrist joint that belongs to no finger.
"""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest
import torch

from lerobot_anydexrt.baselines.geort import LOSS_TERMS, N_HYPERPARAMETERS, GeoRT, GeoRTConfig, LossWeights, train_geort
from lerobot_anydexrt.baselines.geort_losses import CURVATURE_STEP_M, PINCH_THRESHOLD_M, geort_losses
from lerobot_anydexrt.errors import AnyDexRTError, ArtifactError


def _rot(angle: torch.Tensor, axis: str) -> torch.Tensor:
    c, s, o, z = torch.cos(angle), torch.sin(angle), torch.ones_like(angle), torch.zeros_like(angle)
    rows = {
        "x": [[o, z, z], [z, c, -s], [z, s, c]],
        "z": [[c, -s, z], [s, c, z], [z, z, o]],
    }[axis]
    return torch.stack([torch.stack(r, -1) for r in rows], -2)


def _planar(l1: float, l2: float, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Two links bending from +z toward the palm (+x)."""
    z = torch.zeros_like(a)
    return l1 * torch.stack([torch.sin(a), z, torch.cos(a)], -1) + l2 * torch.stack(
        [torch.sin(a + b), z, torch.cos(a + b)], -1
    )


class ToyHand:
    name = "toy"
    urdf_hash = "toy-v1"
    fingers = ("thumb", "index")
    joint_names = ["palm", "index_abd", "index_pip", "index_dip", "thumb_rot", "thumb_flex", "wrist"]
    finger_joints = {"thumb": np.array([0, 4, 5]), "index": np.array([0, 1, 2, 3])}
    lower = np.array([-0.2, -0.3, 0.0, 0.0, 0.0, 0.0, -0.5])
    upper = np.array([0.2, 0.3, 1.5, 1.5, 1.0, 1.2, 0.5])
    thumb_base = (0.03, 0.02, 0.03)  # close enough to the index for the two tips to touch

    def neutral_q(self) -> np.ndarray:
        return np.array([0.0, 0.0, 0.2, 0.2, 0.3, 0.3, 0.1])

    def forward(self, q):
        as_numpy = not isinstance(q, torch.Tensor)
        qt = torch.as_tensor(q, dtype=torch.float64)
        index = (
            torch.tensor([0.0, 0.02, 0.09])
            + (_rot(qt[..., 1], "x") @ _planar(0.045, 0.03, qt[..., 2], qt[..., 3])[..., None])[..., 0]
        )
        thumb = (
            torch.tensor(self.thumb_base)
            + (_rot(qt[..., 4], "z") @ _planar(0.04, 0.03, qt[..., 5], qt[..., 5] * 0.5)[..., None])[..., 0]
        )
        tips = (_rot(qt[..., 0], "z")[..., None, :, :] @ torch.stack([thumb, index], -2)[..., None])[..., 0]
        frames = torch.eye(3, dtype=tips.dtype).expand(*tips.shape[:-1], 3, 3)
        return (tips.numpy(), frames.numpy()) if as_numpy else (tips, frames)


def _uniform(hand: ToyHand, n: int, seed: int) -> SimpleNamespace:
    rng = np.random.default_rng(seed)
    q = hand.lower + rng.random((n, len(hand.lower))) * (hand.upper - hand.lower)
    return SimpleNamespace(q=q, tips=hand.forward(q)[0])


def _human(n: int = 600, seed: int = 1) -> np.ndarray:
    """Human-like tips: a scaled copy of the toy workspace, a fifth of the frames pinching thumb to index."""
    hand = ToyHand()
    rng = np.random.default_rng(seed)
    tips = 1.1 * _uniform(hand, n, seed).tips + rng.normal(0, 0.002, (n, 2, 3))
    pinch = rng.random(n) < 0.2
    tips[pinch, 0] = tips[pinch, 1] + rng.normal(0, 0.004, (pinch.sum(), 3))
    rest = rng.normal([0.0, 0.0, 0.1], 0.02, (n, 3, 3))
    return np.concatenate([tips, rest], axis=1)


SMALL = GeoRTConfig(steps=150, batch=128, fk_epochs=20, fk_samples=4000, human_points=2000, seed=3)


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    """Tiny networks on a shared 2-core machine: one thread avoids OpenMP contention (several times faster)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _train(config: GeoRTConfig = SMALL, human: np.ndarray | None = None) -> GeoRT:
    hand = ToyHand()
    human = _human() if human is None else human
    return train_geort(hand, human, config, samples=_uniform(hand, config.fk_samples, config.seed), progress=False)


@pytest.fixture(scope="module")
def trained() -> GeoRT:
    return _train()


def test_defaults_are_georts_published_recipe():
    assert N_HYPERPARAMETERS == 4
    assert LOSS_TERMS == ("direction", "chamfer", "curvature", "pinch")
    assert dataclasses.astuple(LossWeights()) == (1.0, 80.0, 0.1, 1.0)
    config = GeoRTConfig()
    assert (config.lr, config.batch, config.fk_lr, config.fk_batch, config.fk_epochs) == (1e-4, 2048, 5e-4, 256, 200)
    assert config.steps == 200 * 25  # 200 epochs over 50k points per finger in batches of 2048
    assert config.fk_steps == 200 * math.ceil(98_000 / 256)
    model = GeoRT.for_hand(ToyHand(), SMALL)
    assert model.ik.sizes == (3, 128, 128, 4) and model.fk.sizes == (4, 128, 128, 3)
    assert [n.num_features for n in model.ik.norms] == [2 * 128, 2 * 128]


def test_the_map_spans_the_workspace_not_a_point(trained: GeoRT):
    """The failure of a plain MLP on metre inputs: every human point mapped to one robot point."""
    x = _human(400, seed=8)
    mapped = trained.map_fingertips(x)
    reach = _uniform(ToyHand(), 2000, seed=12).tips
    extent, workspace = np.ptp(mapped, axis=0).max(-1), np.ptp(reach, axis=0).max(-1)
    assert np.all(extent > 0.3 * workspace), (extent, workspace)


def test_batchnorm_trains_on_batch_statistics_and_retargets_with_running_ones(trained: GeoRT):
    assert not trained.training and not trained.fk.training
    x = _human(64, seed=13)
    single = np.concatenate([trained.retarget(x[i : i + 1], None) for i in range(4)])
    assert np.allclose(single, trained.retarget(x[:4], None), atol=1e-6)  # eval: a row does not depend on its batch
    trained.train()
    assert trained.ik.training and not trained.fk.training  # a fitted FK stays frozen
    trained.eval()


def test_neural_fk_is_fitted_once_per_hand_and_reused(tmp_path):
    tiny = dataclasses.replace(SMALL, steps=2, fk_epochs=2)
    first = train_geort(
        ToyHand(), _human(), tiny, samples=_uniform(ToyHand(), 4000, 0), progress=False, fk_dir=tmp_path
    )
    other_seed = dataclasses.replace(tiny, seed=5)
    samples = _uniform(ToyHand(), 4000, 0)
    second = train_geort(ToyHand(), _human(), other_seed, samples=samples, progress=False, fk_dir=tmp_path)
    assert len(list(tmp_path.iterdir())) == 1 and second.fk_error_mm == first.fk_error_mm
    for a, b in zip(first.fk.state_dict().values(), second.fk.state_dict().values()):
        assert torch.equal(a, b)
    assert not torch.equal(first.ik.w0, second.ik.w0)


def test_shapes_and_joint_limits(trained: GeoRT):
    hand = ToyHand()
    x = _human(50, seed=7)
    q = trained.retarget(x, None)
    assert q.shape == (50, 7) and q.dtype == np.float64
    far = x + np.random.default_rng(0).normal(0, 1.0, x.shape)  # metres away from any hand
    q_far = trained.retarget(far, np.zeros((50, 7)))
    for values in (q, q_far):
        assert np.all(values >= hand.lower - 1e-6) and np.all(values <= hand.upper + 1e-6)
    assert np.allclose(q_far[:, 6], hand.neutral_q()[6])  # the wrist joint belongs to no finger
    assert trained.map_fingertips(x).shape == (50, 2, 3)
    assert trained.map_fingertips(x.reshape(5, 10, 5, 3)).shape == (5, 10, 2, 3)
    assert trained.map_fingertips(x[0]).shape == (2, 3)


def test_shared_joint_is_the_average_of_its_fingers(trained: GeoRT):
    qn = torch.zeros(2, 1, 4)
    qn[0, 0, 0], qn[1, 0, 0] = -1.0, 1.0  # thumb asks the palm joint for its lower, index for its upper limit
    q = trained.denormalise(qn)[0].numpy()
    assert q[0] == pytest.approx(0.0, abs=1e-6)
    assert q[1] == pytest.approx(0.0, abs=1e-6)  # index abduction at mid-range


def test_neural_fk_error_decreases_and_is_small():
    short = _train(dataclasses.replace(SMALL, fk_epochs=1, steps=1))
    long = _train(dataclasses.replace(SMALL, fk_epochs=40, steps=1))
    assert len(long.fk_error_mm) == 2
    assert max(long.fk_error_mm) < 0.5 * min(short.fk_error_mm)
    assert max(long.fk_error_mm) < 3.0  # mm, on a ~10 cm workspace


def test_neural_fk_tracks_the_hand(trained: GeoRT):
    samples = _uniform(ToyHand(), 200, seed=11)
    qn = trained.normalise(torch.as_tensor(samples.q, dtype=torch.float32))
    with torch.no_grad():
        predicted = trained.neural_fk(qn).transpose(0, 1).numpy()
    assert np.median(np.linalg.norm(predicted - samples.tips, axis=-1)) < 0.005


@pytest.mark.parametrize("term", ["direction", "chamfer", "pinch"])
def test_loss_term_decreases_when_trained_alone(term: str):
    only = LossWeights(**{name: (1.0 if name == term else 0.0) for name in LOSS_TERMS})
    model = _train(dataclasses.replace(SMALL, steps=200, fk_epochs=3, lr=3e-3, weights=only))
    first, last = np.mean(model.history[term][:3]), np.mean(model.history[term][-10:])
    if term == "direction":  # a mean cosine, negated
        assert last < -0.7 and last < first - 0.3
    else:  # squared distances (the toy's reach bounds how low they can go): down by at least 30 %
        assert last < 0.7 * first


def _loss_inputs(pinch_gap: float = 0.01):
    gen = torch.Generator().manual_seed(0)
    x = 0.05 * torch.randn(2, 64, 3, generator=gen)
    pinch_x = torch.stack([torch.zeros(8, 3), torch.full((8, 3), pinch_gap / np.sqrt(3))])
    return x, pinch_x, torch.ones(8, 1), x.clone(), gen


def test_loss_terms_on_known_maps():
    x, pinch_x, mask, robot, gen = _loss_inputs()
    identity = geort_losses(lambda v: v, x, pinch_x, mask, robot, gen)
    assert identity["direction"].item() == pytest.approx(-1.0, abs=1e-5)
    assert identity["chamfer"].item() == pytest.approx(0.0, abs=1e-12)
    assert identity["curvature"].item() == pytest.approx(0.0, abs=1e-12)
    assert identity["pinch"].item() == pytest.approx(0.01**2, rel=1e-4)
    reverse = geort_losses(lambda v: -3.0 * v, x, pinch_x, mask, robot, gen)
    assert reverse["direction"].item() == pytest.approx(1.0, abs=1e-5)
    assert reverse["chamfer"].item() > 1e-3


def test_curvature_term_is_the_second_difference():
    """f(x) = c |x|^2 e has the second difference 2 c |delta|^2 e, whatever the direction of delta."""
    x, pinch_x, mask, robot, gen = _loss_inputs()
    c = 10.0
    bowl = geort_losses(lambda v: c * v.square().sum(-1, keepdim=True).expand_as(v), x, pinch_x, mask, robot, gen)
    expected = 3 * (2 * c * CURVATURE_STEP_M**2) ** 2
    assert bowl["curvature"].item() == pytest.approx(expected, rel=1e-3)


def test_full_objective_decreases(trained: GeoRT):
    total = np.array(trained.history["total"])
    assert len(total) == SMALL.steps
    assert total[-10:].mean() < total[:10].mean()


def test_same_seed_same_model_other_seed_differs():
    tiny = dataclasses.replace(SMALL, steps=10, fk_epochs=2)
    first, again, other = _train(tiny), _train(tiny), _train(dataclasses.replace(tiny, seed=4))
    x = _human(20, seed=9)
    assert np.array_equal(again.retarget(x, None), first.retarget(x, None))
    assert again.history == first.history and again.fk_error_mm == first.fk_error_mm
    assert not np.allclose(other.retarget(x, None), first.retarget(x, None))


def test_no_pinch_frames_gives_zero_pinch_loss():
    human = _human()
    human[:, 0] = human[:, 1] + np.array([0.0, 3 * PINCH_THRESHOLD_M, 0.0])  # thumb never near the index
    model = _train(dataclasses.replace(SMALL, steps=5, fk_epochs=1), human)
    assert model.history["pinch"] == [0.0] * 5


def test_save_load_round_trip(trained: GeoRT, tmp_path):
    trained.save(tmp_path / "geort")
    loaded = GeoRT.load(tmp_path / "geort", hand=ToyHand())
    x = _human(30, seed=5)
    assert np.array_equal(loaded.retarget(x, None), trained.retarget(x, None))
    assert np.array_equal(loaded.map_fingertips(x), trained.map_fingertips(x))
    assert loaded.config == trained.config and loaded.fingers == trained.fingers
    assert loaded.fk_error_mm == trained.fk_error_mm and loaded.history == trained.history
    assert not list((tmp_path / "geort").glob("*.pkl")) and not list((tmp_path / "geort").glob("*.pt"))


def test_load_refuses_other_hand_and_missing_files(trained: GeoRT, tmp_path):
    trained.save(tmp_path / "geort")
    other = ToyHand()
    other.urdf_hash = "changed"
    with pytest.raises(ArtifactError, match="trained for hand"):
        GeoRT.load(tmp_path / "geort", hand=other)
    with pytest.raises(ArtifactError, match="cannot read"):
        GeoRT.load(tmp_path / "nothing")


def test_bad_input_is_one_clear_error(trained: GeoRT):
    with pytest.raises(AnyDexRTError, match="shape"):
        trained.retarget(np.zeros((4, 4, 3)), None)
    with pytest.raises(AnyDexRTError, match="NaN"):
        trained.retarget(np.full((2, 5, 3), np.nan), None)
    bad = ToyHand()
    bad.upper = bad.lower.copy()
    with pytest.raises(AnyDexRTError, match="joint limits"):
        train_geort(bad, _human(), SMALL, samples=_uniform(ToyHand(), 100, 0), progress=False)
    with pytest.raises(AnyDexRTError, match="steps"):
        GeoRTConfig(steps=0)


def test_on_step_sees_every_ik_step_of_the_run():
    """The checkpoint hook (`bench/geort_check.py`): 1-based steps, the model as trained so far."""
    hand, config = ToyHand(), dataclasses.replace(SMALL, steps=4, fk_epochs=1)
    seen = []
    model = train_geort(
        hand,
        _human(),
        config,
        samples=_uniform(hand, config.fk_samples, config.seed),
        progress=False,
        on_step=lambda step, m: seen.append((step, len(m.history["total"]))),
    )
    assert seen == [(1, 1), (2, 2), (3, 3), (4, 4)] and len(model.history["total"]) == 4
