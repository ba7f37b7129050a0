"""HandModel: shapes and dtypes, FK against yourdfpy (which applies <mimic> itself), frames, gradients."""

from __future__ import annotations

import numpy as np
import pytest
import torch
import yourdfpy

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands import HandModel, builtin_hands, load_hand

from .conftest import TOY_SPEC, TOY_URDF


def _yourdfpy_tips(urdf_path, hand: HandModel, q: np.ndarray) -> np.ndarray:
    robot = yourdfpy.URDF.load(
        str(urdf_path), load_meshes=False, build_collision_scene_graph=False, load_collision_meshes=False
    )
    tips = []
    for row in q:
        robot.update_cfg(dict(zip(hand.joint_names, row)))
        tips.append(
            [robot.get_transform(hand.spec.fingers[f].tip_link, hand.spec.root_link)[:3, 3] for f in hand.fingers]
        )
    return np.array(tips)


def test_all_builtin_hands_load_with_the_paper_dof(hands):
    dof = {
        "inspire": 6,
        "ability": 6,
        "xhand": 12,
        "wuji": 20,
        "wuji_left": 20,
        "allegro": 16,
        "leap": 16,
        "shadow": 24,
    }
    assert set(builtin_hands()) == set(dof)
    for name, hand in hands.items():
        assert hand.dof == dof[name] == len(hand.lower) == len(hand.upper)
        assert len(hand.fingers) == (4 if name in ("allegro", "leap") else 5)
        assert np.all(hand.lower <= hand.neutral_q()) and np.all(hand.neutral_q() <= hand.upper)


@pytest.mark.parametrize("name", ["inspire", "ability", "wuji", "leap", "shadow"])
def test_fingertips_match_yourdfpy_including_mimic_joints(hands, name):
    hand = hands[name]
    q = np.random.default_rng(3).uniform(hand.lower, hand.upper, size=(4, hand.dof))
    expected = _yourdfpy_tips(hand.spec.urdf, hand, q)
    if name == "ability":  # its spec turns the URDF root by -90 deg about z: (x, y, z) -> (y, -x, z)
        expected = np.stack([expected[..., 1], -expected[..., 0], expected[..., 2]], axis=-1)
    np.testing.assert_allclose(hand.fingertips(q), expected, atol=1e-6)


def test_mimic_chains_default_axes_and_continuous_joints_match_yourdfpy(write_spec, tmp_path):
    hand = load_hand(write_spec(TOY_SPEC, TOY_URDF))
    # Only actuated joints are inputs: index_dip, middle_pip and middle_dip follow by <mimic>.
    assert hand.joint_names == [
        "thumb_cmc",
        "thumb_ip",
        "index_abd",
        "index_mcp",
        "index_pip",
        "middle_mcp",
        "ring_mcp",
        "ring_pip",
    ]
    assert hand.upper[hand.joint_names.index("ring_pip")] == pytest.approx(np.pi)
    # yourdfpy cannot follow a mimic of a mimic; the same hand with middle_dip = 0.6 middle_mcp + 0.05 written out
    # it can.
    flat_urdf = TOY_URDF.replace(
        '<mimic joint="middle_pip" multiplier="0.5" offset="0.05"/>',
        '<mimic joint="middle_mcp" multiplier="0.6" offset="0.05"/>',
    )
    (tmp_path / "flat").mkdir()
    (tmp_path / "flat" / "toy.urdf").write_text(flat_urdf)
    flat = load_hand(write_spec(TOY_SPEC, name="flat/spec.yaml"))
    q = np.random.default_rng(0).uniform(hand.lower, hand.upper, size=(5, hand.dof))
    np.testing.assert_allclose(hand.fingertips(q), flat.fingertips(q), atol=1e-9)
    np.testing.assert_allclose(flat.fingertips(q), _yourdfpy_tips(flat.spec.urdf, flat, q), atol=1e-6)


def test_numpy_in_numpy_out_torch_in_torch_out_with_any_batch_shape(hands):
    hand = hands["wuji"]
    q = np.random.default_rng(0).uniform(hand.lower, hand.upper, size=(2, 3, hand.dof))
    tips, frames = hand.forward(q)
    assert isinstance(tips, np.ndarray) and tips.shape == (2, 3, 5, 3) and frames.shape == (2, 3, 5, 3, 3)
    assert tips.dtype == np.float64
    single = hand.fingertips(q[0, 0].astype(np.float32))
    assert single.shape == (5, 3) and single.dtype == np.float32
    t_tips, t_frames = hand.forward(torch.as_tensor(q, dtype=torch.float32))
    assert isinstance(t_tips, torch.Tensor) and t_tips.dtype == torch.float32 and t_frames.shape == (2, 3, 5, 3, 3)
    np.testing.assert_allclose(t_tips.numpy(), tips, atol=1e-5)
    np.testing.assert_allclose(hand.fingertip_frames(q), frames)
    assert hand.fingertips(np.zeros((0, hand.dof))).shape == (0, 5, 3)


def test_large_batches_are_split_without_changing_results(hands, monkeypatch):
    import lerobot_anydexrt.hands.model as model

    hand = hands["allegro"]
    q = np.random.default_rng(1).uniform(hand.lower, hand.upper, size=(50, hand.dof))
    whole = hand.forward(q)
    monkeypatch.setattr(model, "FK_CHUNK", 7)
    for a, b in zip(whole, hand.forward(q)):
        np.testing.assert_allclose(a, b)


def test_wrong_joint_vector_length_is_a_clear_error(hands):
    with pytest.raises(AnyDexRTError, match=r"length 20"):
        hands["wuji"].fingertips(np.zeros(19))


def test_frames_are_right_handed_orthonormal_and_follow_the_finger(hands):
    for hand in hands.values():
        q = np.random.default_rng(2).uniform(hand.lower, hand.upper, size=(200, hand.dof))
        tips, frames = hand.forward(q)
        eye = np.broadcast_to(np.eye(3), frames.shape)
        np.testing.assert_allclose(np.swapaxes(frames, -1, -2) @ frames, eye, atol=1e-9)
        np.testing.assert_allclose(np.linalg.det(frames), 1.0, atol=1e-9)
    # Slightly flexed from the open pose, every non-thumb finger points along +z with its palmar axis e3 on +x.
    # (Exactly at the open pose Inspire's fingers bend a few degrees backwards, so e3 points to the back.)
    for hand in hands.values():
        q = hand.neutral_q()
        for roles in hand.roles.values():
            for j, sign in zip(roles.flexion, roles.flexion_sign):
                q[j] += 0.05 * ((hand.upper[j] if sign > 0 else hand.lower[j]) - q[j])
        frames = hand.fingertip_frames(q)[1:]
        assert np.all(frames[:, 2, 0] > 0.9), hand.name  # e1 . z
        assert np.all(frames[:, 0, 2] > 0.9), hand.name  # e3 . x


def test_frame_points_skip_coincident_joints(write_spec, hands):
    toy = load_hand(write_spec(TOY_SPEC, TOY_URDF))
    # thumb_cmc and thumb_ip share an origin, so the previous point falls back to the root.
    assert toy.frame_joints["thumb"] == ("thumb_ip", "root link palm")
    assert toy.frame_joints["index"] == ("index_dip", "index_pip")
    assert hands["shadow"].frame_joints["thumb"] == ("THJ1", "THJ2")


def test_fk_is_differentiable_with_correct_gradients(hands):
    for name in ("inspire", "wuji"):
        hand = hands[name]
        q = torch.tensor(
            np.random.default_rng(4).uniform(hand.lower, hand.upper, size=(3, hand.dof)), requires_grad=True
        )

        def flat_forward(x, hand=hand):
            return torch.cat([t.flatten() for t in hand.forward(x)])

        assert torch.autograd.gradcheck(flat_forward, (q,), eps=1e-6, atol=1e-5, fast_mode=True)
        tips, frames = hand.forward(q)
        (tips.sum() + frames.sum()).backward()
        assert q.grad is not None and torch.isfinite(q.grad).all() and q.grad.abs().sum() > 0


def test_base_rotation_and_tip_offset_are_applied(write_spec):
    plain = load_hand(write_spec(TOY_SPEC, TOY_URDF))
    # The ring tip frame is only turned about z at neutral, so an offset along its z stays along z.
    spec = {
        **TOY_SPEC,
        "base_rotation": [0.0, 0.0, np.pi / 2],
        "fingers": {**TOY_SPEC["fingers"], "ring": {"tip_link": "ring_tip", "tip_offset": [0, 0, 0.01]}},
    }
    turned = load_hand(write_spec(spec, name="turned.yaml"))
    q = plain.neutral_q()
    a, b = plain.fingertips(q), turned.fingertips(q)
    rz = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(b[:3], a[:3] @ rz.T, atol=1e-6)
    np.testing.assert_allclose(b[3], (a[3] + [0, 0, 0.01]) @ rz.T, atol=1e-6)


def test_fixed_joints_are_held_out_of_the_finger_groups(hands):
    shadow = hands["shadow"]
    wrist = {shadow.joint_names.index("WRJ1"), shadow.joint_names.index("WRJ2")}
    assert all(not wrist & set(joints.tolist()) for joints in shadow.finger_joints.values())
    assert shadow.neutral_q()[sorted(wrist)].tolist() == [0.0, 0.0]
    # Every other joint moves exactly one finger on the Shadow hand.
    moved = np.concatenate(list(shadow.finger_joints.values()))
    assert sorted(moved.tolist()) == sorted(set(range(shadow.dof)) - wrist)


def test_urdf_hash_is_the_file_content_hash(hands):
    import hashlib

    hand = hands["leap"]
    assert hand.urdf_hash == hashlib.sha256(hand.spec.urdf.read_bytes()).hexdigest()
