import json
from dataclasses import fields

import numpy as np
import pytest
import torch

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.training import (
    LOSS_TERMS,
    TrainConfig,
    TrainedRetargeter,
    TrainingConstants,
    TrainingData,
    fit,
)

FINGERS = ("thumb", "index", "middle")


def _surface(a, b, scale, offset):
    return np.stack([np.sin(a) * 0.05, b * 0.03, np.cos(a) * 0.05], -1) * scale + offset


def _data(seed=0, n=400, m=3000, with_contact=True):
    """Human fingertips on a curved patch; the robot's patch is the same shape, 1.4x larger and shifted."""
    rng = np.random.default_rng(seed)
    f = len(FINGERS)
    human = _surface(rng.uniform(0, 1.5, (n, f)), rng.uniform(-1, 1, (n, f)), 1.0, 0.0)
    robot = _surface(rng.uniform(0, 1.5, (m, f)), rng.uniform(-1, 1, (m, f)), 1.4, 0.02)
    eye = lambda k: np.broadcast_to(np.eye(3), (k, f, 3, 3)).copy()  # noqa: E731
    t = np.linspace(0, 1.5, 20)
    h_anchor = [_surface(t, 0 * t, 1.0, 0.0) for _ in FINGERS]
    r_anchor = [_surface(t, 0 * t, 1.4, 0.02) for _ in FINGERS]
    contact = labels = None
    if with_contact:
        contact = rng.normal(size=(200, 5, 3)) * 0.03
        labels = (np.linalg.norm(contact[:, 1:f] - contact[:, :1], axis=-1) < 0.04).astype(np.float32)
    return TrainingData(FINGERS, human, eye(n), robot, eye(m), h_anchor, r_anchor, contact, labels)


def _config(**kw):
    """A small run; keyword arguments go to `TrainConfig` or, for the method's constants, `TrainingConstants`."""
    constant_names = {f.name for f in fields(TrainingConstants)}
    constants = {"anchor_batch": 8, "distance_group": 16, "contact_batch": 64}
    constants |= {k: v for k, v in kw.items() if k in constant_names}
    settings = dict(epochs=3, points_per_epoch=256, batch_size=128, progress=False)
    settings |= {k: v for k, v in kw.items() if k not in constant_names}
    return TrainConfig(**settings, constants=TrainingConstants(**constants))


def test_history_shapes_and_losses_decrease():
    data = _data()
    result = fit(data, _config(epochs=6, lr=3e-3))
    assert isinstance(result, TrainedRetargeter)
    assert [h["epoch"] for h in result.history] == list(range(1, 7))
    assert set(result.history[0]) == {"epoch", *LOSS_TERMS, "global_motion", "total", "contact"}
    assert result.history[-1]["total"] < result.history[0]["total"]
    assert result.history[-1]["contact"] < result.history[0]["contact"]
    mapped = result.map_fingertips(data.human_tips[:7])
    assert mapped.shape == (7, 3, 3)
    assert result.contact_probability(np.zeros((4, 5, 3))).shape == (4, 2)


def test_same_seed_same_model_other_seed_differs():
    data = _data()
    a, b, c = (fit(data, _config(seed=s)) for s in (5, 5, 6))
    sa, sb, sc = a.mapper.state_dict(), b.mapper.state_dict(), c.mapper.state_dict()
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    assert all(torch.equal(x, y) for x, y in zip(a.contact.state_dict().values(), b.contact.state_dict().values()))
    assert not torch.equal(sa["net.w0"], sc["net.w0"])
    assert a.history == b.history


@pytest.mark.parametrize("term", LOSS_TERMS)
def test_ablation_removes_the_term(term):
    result = fit(_data(with_contact=False), _config(epochs=1, ablate=(term,)))
    assert term not in result.history[0] and "contact" not in result.history[0]
    kept = {t for t in LOSS_TERMS if t != term} | ({"global_motion"} if term != "motion" else set())
    assert set(result.history[0]) == {"epoch", "total", *kept}  # the direction term goes with the motion term
    assert result.contact is None


def test_full_chamfer_adds_the_reverse_term():
    data = _data(with_contact=False)
    one_step = dict(epochs=1, points_per_epoch=128)
    partial = fit(data, _config(**one_step)).history[0]["chamfer"]
    full = fit(data, _config(**one_step, full_chamfer=True)).history[0]["chamfer"]
    assert full > partial  # same first batch and initialisation; the robot -> human half adds to it


def test_anchor_training_pulls_anchors_to_their_partners():
    data = _data(with_contact=False)
    result = fit(data, _config(epochs=15, lr=3e-3))

    def error(r):
        return np.mean(
            [
                np.linalg.norm(r.map_fingertips(np.repeat(h[:, None], 3, 1))[:, f] - ra, axis=-1).mean()
                for f, (h, ra) in enumerate(zip(data.human_anchors, data.robot_anchors))
            ]
        )

    untrained = fit(data, _config(epochs=1, lr=1e-9))
    assert error(result) < 0.5 * error(untrained)


def test_bad_settings_and_data_raise():
    with pytest.raises(AnyDexRTError, match="Unknown loss term"):
        TrainConfig(ablate=("dist",))
    with pytest.raises(AnyDexRTError):
        TrainConfig(ablate=LOSS_TERMS)
    with pytest.raises(AnyDexRTError):
        TrainConfig(full_chamfer=True, ablate=("chamfer",))
    with pytest.raises(AnyDexRTError):
        TrainConfig(batch_size=0)
    with pytest.raises(AnyDexRTError):
        TrainConfig.from_dict({"epochs": 2, "learning_rate": 1.0})
    cfg = TrainConfig(ablate=("anchor",), seed=3)
    assert TrainConfig.from_dict(cfg.to_dict()) == cfg
    assert cfg.total_steps == cfg.epochs * cfg.steps_per_epoch
    data = _data()
    with pytest.raises(AnyDexRTError):
        TrainingData(
            FINGERS,
            data.human_tips[:, :2],
            data.human_frames,
            data.robot_tips,
            data.robot_frames,
            data.human_anchors,
            data.robot_anchors,
        )
    with pytest.raises(AnyDexRTError):
        TrainingData(
            FINGERS,
            data.human_tips,
            data.human_frames,
            data.robot_tips,
            data.robot_frames,
            data.human_anchors,
            data.robot_anchors,
            data.contact_tips,
            data.contact_labels * 2,
        )
    with pytest.raises(AnyDexRTError, match="anchor"):
        fit(
            TrainingData(
                FINGERS,
                data.human_tips,
                data.human_frames,
                data.robot_tips,
                data.robot_frames,
                [np.zeros((0, 3))] * 3,
                [np.zeros((0, 3))] * 3,
            ),
            _config(),
        )


def test_hand_scales_widen_the_human_normaliser_and_reject_bad_factors():
    data = _data()
    plain = fit(data, _config(hand_scales=(1.0,)))
    scaled = fit(data, _config(hand_scales=(0.8, 1.0, 1.2)))
    # Scaled copies about the wrist stretch the normalised range by the largest factor's reach.
    assert np.all(scaled.human_norm.scale > plain.human_norm.scale * 1.1)
    assert scaled.config.to_dict()["hand_scales"] == [0.8, 1.0, 1.2]
    for bad in ((), (1.0, 0.0), (-1.0,)):
        with pytest.raises(AnyDexRTError, match="hand_scales"):
            _config(hand_scales=bad)


def test_contact_augmentation_settings_change_the_classifier_and_are_checked():
    data = _data()
    on = fit(data, _config())
    off = fit(data, _config(contact_shift_m=0.0, contact_scale=0.0))
    assert not torch.equal(on.contact.net.w0, off.contact.net.w0)
    with pytest.raises(AnyDexRTError, match="contact_scale"):
        _config(contact_scale=1.5)
    with pytest.raises(AnyDexRTError, match="contact_widen_m must be >= 0"):
        _config(contact_widen_m=-0.01)


def test_the_classifier_kept_is_the_average_of_its_steps():
    data = _data()
    averaged = fit(data, _config())
    last = fit(data, _config(contact_average=0.0))  # the last step's weights
    # the classifier's steps are the same in both runs; only what is kept differs, and the mapper not at all
    assert all(
        torch.equal(x, y) for x, y in zip(averaged.mapper.state_dict().values(), last.mapper.state_dict().values())
    )
    assert not torch.equal(averaged.contact.net.w0, last.contact.net.w0)
    assert averaged.history == last.history
    assert TrainConfig().contact_decay == 0.99  # the default run: 200 steps x 4 classifier steps
    assert TrainConfig(epochs=5).contact_decay < 0.97  # a short run averages over its own end only
    for bad in (1.5, -0.1):
        with pytest.raises(AnyDexRTError, match="contact_average"):
            _config(contact_average=bad)


def test_input_jitter_changes_the_mapper_is_checked_and_old_manifests_read_as_off():
    data = _data()
    on, off = fit(data, _config()), fit(data, _config(input_jitter=0.0))
    assert not torch.equal(on.mapper.net.w0, off.mapper.net.w0)
    with pytest.raises(AnyDexRTError, match="input_jitter"):
        _config(input_jitter=-0.1)
    flat = {k: v for k, v in TrainConfig().to_dict().items() if k != "constants"}
    written_before = flat | {k: v for k, v in TrainConfig().to_dict()["constants"].items() if k != "input_jitter"}
    assert TrainConfig.from_dict(written_before).constants.input_jitter == 0.0


def test_robot_headroom_and_thumb_factor_are_checked_and_old_manifests_read_as_before_them():
    with pytest.raises(AnyDexRTError, match="robot_headroom"):
        _config(robot_headroom=0.5)
    with pytest.raises(AnyDexRTError, match="global_motion_thumb_factor"):
        _config(global_motion_thumb_factor=0.0)
    written_before = TrainConfig().to_dict()
    del written_before["constants"]["robot_headroom"], written_before["constants"]["global_motion_thumb_factor"]
    constants = TrainConfig.from_dict(written_before).constants
    assert constants.robot_headroom == 0.0 and constants.global_motion_thumb_factor == 1.0


def test_the_thumb_factor_changes_the_mapper():
    data = _data()
    plain, thumb = (
        fit(data, _config(global_motion_thumb_factor=1.0)),
        fit(data, _config(global_motion_thumb_factor=4.0)),
    )
    assert not torch.equal(plain.mapper.net.w0, thumb.mapper.net.w0)


def test_manifests_round_trip_and_flat_manifests_written_before_the_split_load():
    config = _config(epochs=4, lr=3e-3, motion_step_m=(0.002, 0.02))
    assert TrainConfig.from_dict(json.loads(json.dumps(config.to_dict()))) == config
    flat = {k: v for k, v in config.to_dict().items() if k != "constants"} | config.to_dict()["constants"]
    assert TrainConfig.from_dict(flat) == config
    with pytest.raises(AnyDexRTError, match="Unknown training setting"):
        TrainConfig.from_dict(config.to_dict() | {"constants": {"learning_rate": 1.0}})


def test_the_pinch_term_pulls_mapped_pinching_pairs_together():
    data = _data()
    pinching = data.contact_labels[:, 0] > 0

    def gap(result):
        mapped = result.map_fingertips(data.contact_tips[pinching])
        return np.linalg.norm(mapped[:, 0] - mapped[:, 1], axis=-1)

    without = fit(data, _config(epochs=8, lr=3e-3))
    with_term = fit(data, _config(epochs=8, lr=3e-3, pinch_weight=5.0))
    assert "pinch" in with_term.history[-1] and "pinch" not in without.history[-1]
    assert np.median(gap(with_term)) < 0.8 * np.median(gap(without))
