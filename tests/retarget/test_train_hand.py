"""`train` on a real hand with simulated-operator data, at a tiny size (mechanics, not quality)."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.human.anchors import human_anchors
from lerobot_anydexrt.human.data import HumanData
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.pinch import pinch_set
from lerobot_anydexrt.retarget.simulated_guidance import (
    approximate_human_anchors,
    simulated_contact_data,
    simulated_free_motion,
    transfer,
)
from lerobot_anydexrt.retarget.training import TrainConfig, TrainingConstants, train

TINY = dict(
    epochs=2,
    points_per_epoch=128,
    batch_size=128,
    robot_table_size=3000,
    progress=False,
    constants=TrainingConstants(anchor_batch=8, distance_group=16, contact_batch=32),
)


@pytest.fixture(scope="module")
def session():
    op = SimulatedOperator.create(2)
    glove = SimulatedGlove(op, seed=0)
    human = simulated_free_motion(op, glove, 300, np.random.default_rng(0))
    anchors = human_anchors(op, np.random.default_rng(1), measure=glove.keypoints)
    q, _ = pinch_set(op, 40, np.random.default_rng(2))
    return human, anchors, glove.measure(q).measured


@pytest.mark.parametrize("hand_name", ["wuji", "allegro"])
def test_train_gives_a_retargeter_for_the_hand(session, hand_name):
    human, anchors, contact = session
    hand = load_hand(hand_name)
    trained = train(hand, human, anchors, TrainConfig(**TINY), contact_data=contact)
    n_f = len(hand.fingers)
    assert trained.hand_name == hand.name and trained.fingers == hand.fingers
    assert trained.map_fingertips(human.fingertips[:4]).shape == (4, n_f, 3)
    assert trained.contact_probability(human.fingertips[:4]).shape == (4, n_f - 1)
    assert len(trained.history) == 2 and "contact" in trained.history[0] and "anchor" in trained.history[0]
    assert trained.human_norm.n_fingers == trained.robot_norm.n_fingers == n_f
    # The training hand's size, for matching other operators to it at run time.
    assert trained.palm_length_m == pytest.approx(operator_palm_length(human.keypoints))
    fingertips_only = HumanData(fingertips=human.fingertips, frames=human.frames, labels=human.labels)
    assert train(hand, fingertips_only, anchors, TrainConfig(**TINY), contact_data=contact).palm_length_m is None


def test_anchors_are_required_unless_ablated(session):
    human, _, contact = session
    hand = load_hand("wuji")
    with pytest.raises(AnyDexRTError, match="anchors"):
        train(hand, human, None, TrainConfig(**TINY), contact_data=contact)
    trained = train(hand, human, None, TrainConfig(**TINY, ablate=("anchor",)), contact_data=contact)
    assert "anchor" not in trained.history[0]
    unlabelled = HumanData(fingertips=contact.fingertips, frames=contact.frames)
    with pytest.raises(AnyDexRTError, match="labels"):
        train(hand, human, None, TrainConfig(**TINY, ablate=("anchor",)), contact_data=unlabelled)


def test_transfer_maps_one_cloud_onto_the_other():
    rng = np.random.default_rng(0)
    source = rng.uniform(-1, 1, (500, 5, 3)) * 0.02
    target = source * 1.5 + 0.1
    np.testing.assert_allclose(transfer(source[:10], source, target), target[:10], atol=1e-12)


def test_transfer_matches_the_clouds_boxes_in_the_wrist_frame():
    # Two differently shaped clouds share the wrist frame's axes, not their principal axes.
    from lerobot_anydexrt.retarget.normalization import bounding_box

    rng = np.random.default_rng(1)
    u = rng.uniform(0, 1, (2000, 5, 3))
    source = np.stack([u[..., 0], u[..., 1] * 0.3, u[..., 2] * u[..., 0]], -1) * 0.05  # a wedge
    target = rng.uniform(-1, 1, (2000, 5, 3)) * [0.03, 0.02, 0.04] + 0.1
    wrist_centre, _ = bounding_box(source, principal_axes=False)
    assert np.abs(bounding_box(source)[0] - wrist_centre).max() > 1e-3  # the wedge's two boxes differ
    np.testing.assert_allclose(
        transfer(wrist_centre, source, target), bounding_box(target, principal_axes=False)[0], atol=1e-12
    )


def test_transfer_widens_the_target_box_about_its_centre():
    from lerobot_anydexrt.retarget.normalization import bounding_box

    rng = np.random.default_rng(2)
    source = rng.uniform(-1, 1, (500, 5, 3)) * 0.02
    target = rng.uniform(-1, 1, (800, 5, 3)) * [0.03, 0.02, 0.04] + 0.1
    centre, _ = bounding_box(target, principal_axes=False)
    points = source[:10]
    np.testing.assert_allclose(
        transfer(points, source, target, spread=1.5) - centre, 1.5 * (transfer(points, source, target) - centre)
    )


def test_simulated_guidance_lands_in_the_users_space(session):
    from lerobot_anydexrt.retarget.simulated_guidance import ANCHOR_SPREAD

    human = session[0]
    lo, hi = human.fingertips.min(0), human.fingertips.max(0)
    margin = (0.25 + (ANCHOR_SPREAD - 1) / 2) * (hi - lo)  # the user's box, widened by the spread
    anchors = approximate_human_anchors(human, seed=0)
    for kind in ("lateral", "bending"):
        tips = anchors.tips(kind)  # (5, K0, 3): each digit's own tip
        assert tips.shape == (5, 5, 3)
        for f in range(5):
            assert np.all(tips[f] > lo[f] - margin[f]) and np.all(tips[f] < hi[f] + margin[f])
    contact = simulated_contact_data(human, n=60, seed=0)
    assert contact.fingertips.shape == (60, 5, 3) and contact.labels.shape == (60, 4)
    assert contact.labels.any() and not contact.labels.all()


def test_contact_data_falls_back_to_the_simulated_operator(session, monkeypatch):
    from lerobot_anydexrt.retarget import training

    human, anchors, contact = session
    calls = []
    monkeypatch.setattr(training, "simulated_contact_data", lambda h, seed: calls.append(seed) or contact)
    hand = load_hand("wuji")
    no_pinch = HumanData(fingertips=human.fingertips, frames=human.frames, labels=np.zeros((len(human), 4), bool))
    trained = train(hand, no_pinch, anchors, TrainConfig(**TINY, seed=3))
    assert calls == [3] and trained.contact is not None  # one-class labels cannot train a classifier
    train(hand, contact, anchors, TrainConfig(**TINY))  # a labelled recording with both classes is used as is
    assert calls == [3]


def test_robot_headroom_trains_the_mapper_on_a_narrower_robot_range(session):
    human, anchors, contact = session
    hand = load_hand("wuji")
    room = TrainingConstants(anchor_batch=8, distance_group=16, contact_batch=32, robot_headroom=0.25)
    default = train(hand, human, anchors, TrainConfig(**TINY), contact_data=contact)
    narrow = train(hand, human, anchors, TrainConfig(**TINY | {"constants": room}), contact_data=contact)
    assert np.all(narrow.robot_norm.scale < default.robot_norm.scale)  # each finger's robot samples span less
