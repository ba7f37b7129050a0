from dataclasses import dataclass

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import load_hand
from lerobot_anydexrt.retarget.robot_anchors import (
    ANCHOR_KINDS,
    BENDING,
    LATERAL,
    anchor_configurations,
    anchor_kinds,
    anchor_pairs,
    robot_anchor_tips,
    shared_joints,
)


@pytest.fixture(scope="module")
def wuji():
    return load_hand("wuji")


def _progress(tips):
    """Position of each anchor along its trajectory's start-to-end direction."""
    way = tips[-1] - tips[0]
    return (tips - tips[0]) @ way / np.linalg.norm(way)


@pytest.mark.parametrize("kind", [LATERAL, BENDING])
def test_anchors_are_reachable_and_ordered_by_t(wuji, kind):
    t = np.linspace(0.0, 1.0, 25)
    for finger in wuji.fingers:
        q = anchor_configurations(wuji, finger, kind, t)
        assert np.all(q >= wuji.lower - 1e-12) and np.all(q <= wuji.upper + 1e-12)
        tips = robot_anchor_tips(wuji, finger, kind, t)
        f = wuji.fingers.index(finger)
        on_robot = wuji.fingertips(q)[:, f]  # FK of in-limit joints: on the robot's workspace
        assert np.allclose(tips, on_robot, atol=1e-9) or (
            kind == LATERAL and np.allclose(tips, on_robot[::-1], atol=1e-9)
        )
        assert np.linalg.norm(tips[-1] - tips[0]) > 0.02  # a real sweep, several cm
        steps = np.diff(tips, axis=0)
        assert np.all(np.linalg.norm(steps, axis=-1) > 1e-5)  # every t gives its own anchor
        assert np.all((steps[1:] * steps[:-1]).sum(-1) > 0)  # a smooth path that never turns back
        if kind == LATERAL:
            assert np.all(np.diff(_progress(tips)) > 0)
        elif finger != "thumb":
            assert np.all(np.diff(tips[: len(t) // 2, 0]) > 0)  # curls toward the palm (+x) as t grows
        # other fingers stay at neutral
        others = [j for j in range(wuji.dof) if j not in set(wuji.finger_joints[finger])]
        np.testing.assert_array_equal(q[:, others], np.broadcast_to(wuji.neutral_q()[others], (len(t), len(others))))


def test_bending_follows_the_lambda_rule(wuji):
    roles = wuji.roles["index"]
    q = anchor_configurations(wuji, "index", BENDING, np.array([0.5]), lam=2.0)[0]
    mcp, pip, dip = roles.flexion
    assert q[mcp] == pytest.approx(np.pi / 4) and q[pip] == pytest.approx(np.pi / 4)
    assert q[dip] == pytest.approx(np.pi / 8)
    assert q[roles.abduction[0]] == pytest.approx(wuji.neutral_q()[roles.abduction[0]])


def test_lateral_runs_toward_the_thumb_and_pairs_with_human_anchors(wuji):
    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.operator import SimulatedOperator

    t = np.linspace(0.0, 1.0, 11)
    for finger in wuji.fingers:
        assert np.all(np.diff(robot_anchor_tips(wuji, finger, LATERAL, t)[:, 1]) > 0)  # t = 1 at the +y end
    anchors = human_anchors(SimulatedOperator.create(0), np.random.default_rng(0))
    human, robot = anchor_pairs(wuji, anchors)
    assert len(human) == len(robot) == 5
    for f, (h, r) in enumerate(zip(human, robot)):
        assert h.shape == r.shape == (150, 3)
        # human and robot lateral sweeps both move toward +y, bending both move palmar first
        assert h[49, 1] > h[0, 1] and r[49, 1] > r[0, 1]
        if f:
            assert h[70, 0] > h[50, 0] and r[70, 0] > r[50, 0]


def test_anchor_pairs_use_the_anchor_sets_bending_lambda(wuji):
    from lerobot_anydexrt.human.anchors import AnchorSet, human_anchors
    from lerobot_anydexrt.human.operator import SimulatedOperator

    anchors = human_anchors(SimulatedOperator.create(0), np.random.default_rng(0))
    f = wuji.fingers.index("index")
    for lam in (1.5, 3.0):
        tagged = AnchorSet(anchors.hand_tips, anchors.t, {**anchors.meta, "bending_lambda": lam})
        _, robot = anchor_pairs(wuji, tagged)
        t = tagged.interpolated().t[BENDING][f]
        np.testing.assert_allclose(robot[f][-len(t) :], robot_anchor_tips(wuji, "index", BENDING, t, lam=lam))
    untagged = AnchorSet(anchors.hand_tips, anchors.t, {k: v for k, v in anchors.meta.items() if k != "bending_lambda"})
    _, robot = anchor_pairs(wuji, untagged)
    t = untagged.interpolated().t[BENDING][f]
    np.testing.assert_allclose(robot[f][-len(t) :], robot_anchor_tips(wuji, "index", BENDING, t))


def test_one_dof_finger_bends(wuji):
    inspire = load_hand("inspire")
    tips = robot_anchor_tips(inspire, "index", BENDING, np.linspace(0, 1, 10))
    assert np.linalg.norm(tips[-1] - tips[0]) > 0.03


def test_fingers_without_a_lateral_joint_get_bending_pairs_only():
    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.operator import SimulatedOperator

    inspire = load_hand("inspire")  # 1-DoF fingers; the thumb has its yaw joint
    assert anchor_kinds(inspire, "thumb") == ANCHOR_KINDS
    assert anchor_kinds(inspire, "index") == (BENDING,)
    anchors = human_anchors(SimulatedOperator.create(0), np.random.default_rng(0))
    human, robot = anchor_pairs(inspire, anchors)
    assert [len(r) for r in robot] == [150, 100, 100, 100, 100]
    bending = anchors.interpolated().tips(BENDING)
    np.testing.assert_allclose(human[1], bending[1])
    np.testing.assert_allclose(
        robot[1], robot_anchor_tips(inspire, "index", BENDING, anchors.interpolated().t[BENDING][1])
    )


@dataclass
class _Roles:
    flexion: tuple
    flexion_sign: tuple
    abduction: tuple
    abduction_limit: float | None = None


class _ToyHand:
    """Two fingers sharing joint 0 (a palm joint); the tip is the joint vector itself."""

    fingers = ("thumb", "index")
    lower = np.array([-1.0, -1.0, -0.5])
    upper = np.array([1.0, 1.0, 0.5])
    finger_joints = {"thumb": np.array([0, 1]), "index": np.array([0, 2])}
    roles = {"thumb": _Roles((0, 1), (1, -1), ()), "index": _Roles((0,), (1,), (2,))}

    def neutral_q(self):
        return np.zeros(3)

    def fingertips(self, q):
        return np.stack([q, q], axis=-2)


def test_shared_joints_stay_neutral_and_signs_are_followed():
    hand = _ToyHand()
    assert shared_joints(hand) == {0}
    q = anchor_configurations(hand, "thumb", BENDING, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_array_equal(q[:, 0], 0.0)
    np.testing.assert_allclose(q[:, 1], [0.0, -np.pi / 4, -1.0])  # sign -1, clipped at the limit
    lat = anchor_configurations(hand, "index", LATERAL, np.array([0.0, 1.0]))
    np.testing.assert_allclose(lat[:, 2], [-0.5, 0.5])
    # the toy tip's y is joint 1, which the index lateral sweep does not move: no flip, t as given
    np.testing.assert_allclose(robot_anchor_tips(hand, "index", LATERAL, np.array([0.0, 1.0]))[:, 2], [-0.5, 0.5])
    # the toy thumb has no abduction joint: no lateral pairs for it
    assert anchor_kinds(hand, "thumb") == (BENDING,) and anchor_kinds(hand, "index") == ANCHOR_KINDS


def test_bad_requests_raise(wuji):
    with pytest.raises(AnyDexRTError):
        robot_anchor_tips(wuji, "sixth", BENDING, np.linspace(0, 1, 3))
    with pytest.raises(AnyDexRTError):
        robot_anchor_tips(wuji, "index", "twist", np.linspace(0, 1, 3))
    with pytest.raises(AnyDexRTError):
        robot_anchor_tips(wuji, "index", BENDING, np.array([0.0, 1.5]))
