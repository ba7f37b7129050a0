"""The nearest-neighbour solver on real hand tables: accuracy, per-finger independence, shared joints,
continuity, deduplication of low-DoF fingers, optional IK and its per-finger step, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.solver import FingerSolver, SolverConfig, blend_joints, shared_joints


@pytest.fixture(scope="module")
def wuji():
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.hands.tables import sample_table

    hand = load_hand("wuji")
    return hand, sample_table(hand, n=20_000, seed=0), sample_table(hand, n=200, seed=1)


@pytest.fixture(scope="module")
def solver(wuji):
    hand, table, _ = wuji
    return FingerSolver(hand, table.q, table.tips)


def test_hits_forward_kinematics_targets_within_millimetres(wuji, solver):
    hand, _, targets = wuji
    q = solver.solve(targets.tips)
    err = np.linalg.norm(hand.fingertips(q) - targets.tips, axis=-1)
    assert q.shape == (len(targets.q), hand.dof)
    assert np.median(err) < 3e-3
    assert np.all(q >= hand.lower - 1e-9) and np.all(q <= hand.upper + 1e-9)


def test_single_frame_matches_batch(wuji, solver):
    _, _, targets = wuji
    batch = solver.solve(targets.tips[:5])
    one = np.stack([solver.solve_one(t, None) for t in targets.tips[:5]])
    np.testing.assert_array_equal(batch, one)


def test_moving_one_finger_changes_only_its_joints(wuji, solver):
    hand, _, targets = wuji
    base = targets.tips[:1].copy()
    moved = base.copy()
    moved[0, 2] += [0.0, 0.0, -0.01]  # the middle fingertip only
    q0, q1 = solver.solve(base)[0], solver.solve(moved)[0]
    middle = hand.finger_joints["middle"]
    others = np.setdiff1d(np.arange(hand.dof), middle)
    assert not np.allclose(q0[middle], q1[middle])
    np.testing.assert_array_equal(q0[others], q1[others])


def test_continuity_prefers_the_previous_configuration(wuji):
    hand, table, targets = wuji
    solver = FingerSolver(hand, table.q, table.tips, SolverConfig(continuity_m=1e-3, blend=1))
    rng = np.random.default_rng(0)
    q_prev = solver.solve(targets.tips)
    nudged = targets.tips + rng.normal(scale=2e-4, size=targets.tips.shape)
    plain = solver.solve(nudged)
    kept = solver.solve(nudged, q_init=q_prev)
    assert np.abs(kept - q_prev).sum() < np.abs(plain - q_prev).sum()
    err_plain = np.linalg.norm(hand.fingertips(plain) - nudged, axis=-1)
    err_kept = np.linalg.norm(hand.fingertips(kept) - nudged, axis=-1)
    assert np.all(err_kept <= err_plain + solver.config.continuity_m + 1e-9)


def test_without_blending_the_nearest_sample_wins_whatever_the_warm_start(wuji):
    hand, table, targets = wuji
    solver = FingerSolver(hand, table.q, table.tips, SolverConfig(blend=1))
    assert solver.config.continuity_m == 0.0 and solver.k == 1
    q = solver.solve(targets.tips)
    np.testing.assert_array_equal(q, solver.solve(targets.tips, q_init=np.zeros((len(targets.q), hand.dof))))
    brute = np.empty((3, solver.n_fingers), dtype=int)  # exhaustive nearest sample of each finger
    for f in range(solver.n_fingers):
        rows, tips = solver.finger_table(f)
        brute[:, f] = rows[np.linalg.norm(tips[None] - targets.tips[:3, f, None], axis=-1).argmin(-1)]
    np.testing.assert_array_equal(q[:3], solver.table_index_q(brute))


def test_blending_follows_small_motions_the_nearest_sample_ignores(wuji, solver):
    """A 1 mm step of one target: the blended tip moves along it where the nearest sample often stays put."""
    hand, table, targets = wuji
    nearest = FingerSolver(hand, table.q, table.tips, SolverConfig(blend=1))
    assert solver.k == solver.config.blend > 1
    step = np.zeros_like(targets.tips)
    step[:, 1, 0] = 1e-3  # index tip, along x
    moved = {}
    for name, s in (("blend", solver), ("nearest", nearest)):
        before, after = (hand.fingertips(s.solve(t))[:, 1] for t in (targets.tips, targets.tips + step))
        moved[name] = np.linalg.norm(after - before, axis=-1)
    assert (moved["blend"] < 1e-5).mean() < 0.05 < (moved["nearest"] < 1e-5).mean()
    err = {
        name: np.median(np.linalg.norm(hand.fingertips(s.solve(targets.tips)) - targets.tips, axis=-1))
        for name, s in (("blend", solver), ("nearest", nearest))
    }
    assert err["blend"] < err["nearest"]


def test_blend_leaves_out_neighbours_on_another_branch():
    dist = np.array([[0.001, 0.002, 0.002]]) ** 2  # squared, as the kd-trees return them
    joints = np.array([[[0.10, 0.20], [0.12, 0.22], [1.10, 0.20]]])  # the third: 1 rad away on joint 0
    blended = blend_joints(dist, joints, gate_rad=0.4)
    np.testing.assert_allclose(blended, [(4 * joints[0, 0] + joints[0, 1]) / 5], rtol=1e-3)
    np.testing.assert_allclose(blend_joints(dist[:, :1], joints[:, :1], 0.4), joints[:, 0])  # k = 1: the nearest
    np.testing.assert_allclose(
        blend_joints(np.zeros((1, 3)), joints, 0.4), [(joints[0, 0] + joints[0, 1]) / 2]
    )  # exact hits stay finite


def test_continuity_and_blending_are_exclusive():
    with pytest.raises(AnyDexRTError, match="blend=1"):
        SolverConfig(continuity_m=1e-3)
    with pytest.raises(AnyDexRTError, match="at least 1"):
        SolverConfig(blend=0)
    # a manifest from before blending: its continuity rule stands, blending off; a plain one gets the blend
    assert SolverConfig.from_dict({"candidates": 8, "continuity_m": 1e-3}).blend == 1
    assert SolverConfig.from_dict({"candidates": 8, "continuity_m": 0.0}) == SolverConfig()


def test_single_frame_with_continuity_matches_batch(wuji):
    hand, table, targets = wuji
    solver = FingerSolver(hand, table.q, table.tips, SolverConfig(continuity_m=1e-3, blend=1))
    prev = solver.solve(targets.tips[5:10])
    batch = solver.solve(targets.tips[:5], q_init=prev)
    one = np.stack([solver.solve_one(t, p) for t, p in zip(targets.tips[:5], prev)])
    np.testing.assert_array_equal(batch, one)


def test_ik_iterations_refine_towards_the_target(wuji):
    hand, table, targets = wuji
    refined = FingerSolver(hand, table.q, table.tips, SolverConfig(ik_iters=3))
    err = np.linalg.norm(hand.fingertips(refined.solve(targets.tips[:20])) - targets.tips[:20], axis=-1)
    assert np.median(err) < 2e-4


def test_one_finger_step_moves_and_clips_only_that_fingers_joints(wuji, solver):
    hand, _, targets = wuji
    index, others = solver.own[1], np.setdiff1d(np.arange(hand.dof), solver.own[1])
    q = solver.solve(targets.tips[:3])
    q[:, others] = solver.q_high[others] + 0.1  # other fingers outside the table's range: left as they are
    jac = np.full((3, 3, hand.dof), 0.01)
    residual_far = np.full((3, 3), 10.0)  # a residual no step within the range can meet
    stepped = q.copy()
    solver.own_step(stepped, jac, residual_far, 1)
    np.testing.assert_array_equal(stepped[:, others], q[:, others])
    assert (stepped[:, index] != q[:, index]).any()
    assert (stepped[:, index] >= solver.q_low[index]).all() and (stepped[:, index] <= solver.q_high[index]).all()
    halfway = q.copy()
    solver.own_step(halfway, jac, 1e-4 * residual_far, 1, scale=np.full(3, 0.5))
    whole = q.copy()
    solver.own_step(whole, jac, 1e-4 * residual_far, 1)
    np.testing.assert_allclose(halfway - q, 0.5 * (whole - q), atol=1e-12)


@pytest.fixture(scope="module")
def reach(wuji):
    """Wuji's whole-range table and the fingertips of its samples that no human-like sample reaches (> 5 mm)."""
    from scipy.spatial import cKDTree

    from lerobot_anydexrt.hands.tables import sample_table

    hand, table, _ = wuji
    whole = sample_table(hand, sampler="uniform", n=20_000, seed=0)
    far = cKDTree(table.tips[:, 1]).query(whole.tips[:, 1])[0] > 5e-3  # beyond the index's human-like reach
    return whole, whole.tips[far][:50]


def test_reach_samples_follow_targets_beyond_the_human_like_poses(wuji, solver, reach):
    hand, table, _ = wuji
    whole, beyond = reach
    assert len(beyond) == 50
    extended = FingerSolver(hand, table.q, table.tips, reach=whole)
    assert (extended.finger_sizes > solver.finger_sizes).all()
    missed = [
        np.linalg.norm(hand.fingertips(s.solve(beyond))[:, 1] - beyond[:, 1], axis=-1) for s in (solver, extended)
    ]
    assert np.median(missed[0]) > 5e-3 and np.median(missed[1]) < 2e-3
    rows, _ = extended.finger_table(1)  # what the pinch templates are built from: the table's own samples
    assert len(rows) == solver.finger_sizes[1]


def test_reach_samples_leave_targets_within_the_table_as_they_were(wuji, solver, reach):
    hand, table, targets = wuji
    nearest = [FingerSolver(hand, table.q, table.tips, SolverConfig(blend=1), reach=r) for r in (None, reach[0])]
    np.testing.assert_array_equal(nearest[1].solve(table.tips[:200]), nearest[0].solve(table.tips[:200]))
    extended = FingerSolver(hand, table.q, table.tips, reach=reach[0])
    missed = [
        np.linalg.norm(hand.fingertips(s.solve(targets.tips)) - targets.tips, axis=-1) for s in (solver, extended)
    ]
    assert np.median(missed[1]) <= np.median(missed[0]) + 1e-4
    np.testing.assert_array_equal(extended.q_low, np.minimum(solver.q_low, reach[0].q.min(0)))
    with pytest.raises(AnyDexRTError, match="reach margin positive"):
        SolverConfig(reach_margin_m=0.0)


def test_low_dof_fingers_are_deduplicated():
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.hands.tables import sample_table

    hand = load_hand("inspire")
    table = sample_table(hand, n=20_000, seed=0)
    solver = FingerSolver(hand, table.q, table.tips)
    assert solver.finger_sizes[1:].max() < 2_000  # a 1-DoF finger: a curve of a few hundred voxels
    err = np.linalg.norm(hand.fingertips(solver.solve(table.tips[:50])) - table.tips[:50], axis=-1)
    assert err[:, 1:].max() < 1e-3


class _LinearHand:
    """Two fingers on three joints; joint 0 moves both (a palm joint): tips are linear in q."""

    fingers = ("thumb", "index")
    joint_names = ["palm", "thumb_flex", "index_flex"]
    finger_joints = {"thumb": np.array([0, 1]), "index": np.array([0, 2])}
    gain = np.array([[[1.0, 0, 0], [0, 1.0, 0], [0, 0, 0]], [[1.0, 0, 0], [0, 0, 1.0], [0, 0, 0]]])  # (F, 3 xyz, D)

    def fingertips(self, q):
        return np.einsum("fxd,...d->...fx", self.gain, q)

    def neutral_q(self):
        return np.zeros(3)


def test_a_joint_shared_by_fingers_is_held_at_neutral():
    hand = _LinearHand()
    rng = np.random.default_rng(0)
    q = rng.uniform(-0.1, 0.1, size=(5_000, 3))
    solver = FingerSolver(hand, q, hand.fingertips(q))
    assert shared_joints(hand).tolist() == [0]
    target = np.array([[[0.0, 0.05, 0.0], [0.0, -0.03, 0.0]]])
    solved = solver.solve(target)[0]
    assert solved[0] == 0.0
    np.testing.assert_allclose(hand.fingertips(solved), target[0], atol=2e-3)


def test_bad_targets_raise_clear_errors(solver, wuji):
    hand = wuji[0]
    with pytest.raises(AnyDexRTError, match="shape"):
        solver.solve(np.zeros((3, 4, 3)))
    with pytest.raises(AnyDexRTError, match="q_init"):
        solver.solve(np.zeros((2, len(hand.fingers), 3)), q_init=np.zeros((1, hand.dof)))
    with pytest.raises(AnyDexRTError, match="table"):
        FingerSolver(hand, np.zeros((10, 3)), np.zeros((10, 5, 3)))


def test_nearest_axes_are_the_frame_axes_of_the_sample_the_search_finds(wuji):
    from lerobot_anydexrt.retarget.solver import frame_axes

    hand, table, targets = wuji
    solver = FingerSolver(hand, table.q, table.tips, table_frames=table.frames)
    axes = solver.nearest_axes(table.tips[:50])  # targets on samples: each finger finds its own sample's frame
    np.testing.assert_allclose(axes, frame_axes(table.frames[:50]), atol=1e-6)
    assert solver.nearest_axes(targets.tips).shape == (len(targets.q), len(hand.fingers), 6)
    with pytest.raises(AnyDexRTError, match="without its table's frames"):
        FingerSolver(hand, table.q, table.tips).nearest_axes(targets.tips)
    with pytest.raises(AnyDexRTError, match="frames"):
        FingerSolver(hand, table.q, table.tips, table_frames=table.frames[:10])
