"""Clock-driven glove sources: the simulated task stream and replay, with an injected clock."""

import numpy as np
import pytest

from lerobot_anydexrt.errors import HumanDataError
from lerobot_anydexrt.frames import MEDIAPIPE_TIPS
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import ReplayGlove
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import SimGlove
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.tasks import HOLD_S, MOVE_S


class FakeClock:
    def __init__(self, t=50.0):
        self.t = t

    def __call__(self):
        return self.t


@pytest.fixture(scope="module")
def sim_pair():
    clock = FakeClock()
    return clock, SimGlove(rate=100, seed=1, clock=clock), SimGlove(rate=100, seed=1, clock=clock)


def test_sim_glove_repeats_for_a_seed_and_ticks_at_the_glove_rate(sim_pair):
    clock, a, b = sim_pair
    a.start(), b.start()
    clock.t += 0.1234
    fa, fb = a.latest(), b.latest()
    assert fa.seq == 12 and fa.host_time == pytest.approx(clock.t - 0.0034)
    np.testing.assert_array_equal(fa.points, fb.points)
    assert fa.points.shape == (21, 3) and a.age() == pytest.approx(0.0034)
    assert a.latest() is fa  # no new tick: the same frame


def test_sim_stream_performs_the_scripted_tasks(sim_pair):
    _, glove, _ = sim_pair
    names = [t.name for t in glove.stream.tasks]
    assert {"reach", "power_grasp", "pinch_index", "pinch_pinky", "press_middle"} <= set(names)
    # Holding a pinch, the operator's true thumb and index tips touch.
    i = names.index("pinch_index")
    kp = glove.skeleton.forward(glove.stream.q_at(i * (MOVE_S + HOLD_S) + MOVE_S + 0.1))
    assert np.linalg.norm(kp[MEDIAPIPE_TIPS[0]] - kp[MEDIAPIPE_TIPS[1]]) < 0.002
    # Motion is smooth at 100 Hz: fingertips move less than 1 cm per frame.
    qs = np.stack([glove.stream.q_at(k / 100) for k in range(int(glove.stream.period * 100))])
    tips = glove.skeleton.forward(qs)[:, list(MEDIAPIPE_TIPS)]
    assert np.max(np.linalg.norm(np.diff(tips, axis=0), axis=-1)) < 0.01


def test_sim_stream_starts_from_the_open_hand_and_later_cycles_wrap(sim_pair):
    """The engage gate looks at the first half second: the operator must be open-handed, not mid-press."""
    _, glove, _ = sim_pair
    stream = glove.stream
    open_q = stream.tasks[0].q
    for t in (0.0, 0.25, 0.5, MOVE_S + 0.1):
        np.testing.assert_allclose(stream.q_at(t), open_q)
    # From the second cycle on, the reach starts where the previous cycle's last task ended.
    np.testing.assert_allclose(stream.q_at(stream.period), stream.tasks[-1].q)


def test_sim_glove_model_can_drop_frames():
    clock = FakeClock()
    glove = SimGlove(
        rate=100, seed=1, clock=clock, glove_model=lambda q, rng: None if rng.random() < 0.5 else np.zeros((21, 3))
    )
    glove.start()
    seqs = set()
    for _ in range(200):
        clock.t += 0.01
        seqs.add(glove.latest().seq)
    assert 40 < len(seqs) < 160  # dropped ticks keep the previous frame (which then ages)


def test_sim_glove_measures_through_the_glove_error_model():
    """`manus` reads the operator's fingertips millimetres off the truth and drops some frames; `ideal` is exact."""
    tips = list(MEDIAPIPE_TIPS)
    ideal, manus = (SimGlove(rate=100, seed=2, clock=FakeClock(), preset=p) for p in ("ideal", "manus"))
    errors, dropped = [], 0
    for tick in range(0, 2000, 4):
        truth = ideal.skeleton.forward(ideal.stream.q_at(tick / 100))[tips]
        np.testing.assert_allclose(ideal.points_at(tick)[tips], truth, atol=1e-9)
        measured = manus.points_at(tick)
        if measured is None:
            dropped += 1
            continue
        errors.append(np.linalg.norm(measured[tips] - truth, axis=-1).mean())
    assert 0.002 < np.median(errors) < 0.03
    assert 0 < dropped < 0.1 * 500


def test_replay_plays_at_rate_then_goes_stale_without_loop():
    clock = FakeClock()
    points = np.arange(10 * 5 * 3, dtype=float).reshape(10, 5, 3) * 1e-3
    replay = ReplayGlove(points, rate=10, loop=False, clock=clock)
    replay.start()
    clock.t += 0.55
    assert replay.latest().seq == 5
    np.testing.assert_array_equal(replay.latest().fingertips, points[5])
    clock.t += 5.0
    assert replay.latest().seq == 9 and replay.age() == pytest.approx(5.55 - 0.9)


def test_replay_loops():
    clock = FakeClock()
    points = np.random.default_rng(0).uniform(0, 0.1, (4, 21, 3))
    replay = ReplayGlove(points, rate=10, loop=True, clock=clock)
    replay.start()
    clock.t += 0.65
    np.testing.assert_array_equal(replay.latest().points, points[6 % 4])


def test_replay_rejects_bad_arrays():
    with pytest.raises(HumanDataError):
        ReplayGlove(np.zeros((3, 7, 3)), rate=10)


def test_replay_opens_human_data_files(tmp_path):
    from lerobot_anydexrt.human.data import HumanData, save_human
    from lerobot_anydexrt.human.skeleton import HandSkeleton
    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.replay import open_replay

    kp = HandSkeleton.from_anthropometry().forward(np.random.default_rng(2).uniform(0, 0.8, (30, 5, 4)))
    np.save(tmp_path / "geort.npy", kp)
    clock = FakeClock()
    replay = open_replay(tmp_path / "geort.npy", episode=0, rate=50, loop=False, clock=clock)
    replay.start()
    clock.t += 0.1
    np.testing.assert_allclose(replay.latest().points, kp[5])

    data = HumanData.from_keypoints(kp, timestamps=np.arange(30) / 25.0)
    timed = open_replay(save_human(tmp_path / "timed.npz", data), episode=0, rate=50, loop=False, clock=clock)
    assert timed.rate == pytest.approx(25.0)
    with pytest.raises(HumanDataError):
        open_replay(tmp_path / "missing.npz", episode=0, rate=50, loop=False)
