"""Bounded, seeded fault injection over the whole chain: nothing obeyed, frozen, escaped or beyond the limits."""

import numpy as np
import pytest

from lerobot_anydexrt import fault_injection as fi


class StubRetargeter:
    """Wuji joints from fingertip distances: moves with the operator, costs nothing (no training)."""

    palm_length_m = None

    def __init__(self):
        from lerobot_anydexrt.hands import load_hand

        hand = load_hand("wuji")
        self.lower, self.span = np.asarray(hand.lower), np.asarray(hand.upper) - np.asarray(hand.lower)

    def set_operator(self, palm_length_m):
        return 1.0

    def reset(self):
        pass

    def retarget(self, tips):
        closure = np.clip((np.linalg.norm(tips, axis=1) - 0.05) / 0.15, 0.0, 1.0)
        return self.lower + self.span * np.repeat(closure, 4)


@pytest.fixture(scope="module")
def campaigns():
    with pytest.MonkeyPatch.context() as mp:  # short bursts: the suite stays fast, the benchmark runs long ones
        mp.setattr(fi, "FAULT_S", 0.6)
        mp.setattr(fi, "RECOVER_S", 1.5)
        return fi.teleop_campaigns(StubRetargeter, bursts=1, seed=3)


@pytest.mark.parametrize("index", range(6))
def test_every_teleop_campaign_counts_its_faults_and_obeys_none(campaigns, index):
    r = campaigns[index]
    assert r.tried > 0 and r.faults >= r.tried, r.as_dict()
    assert (r.obeyed, r.freezes, r.escapes, r.beyond_limits) == (0, 0, 0, 0), r.as_dict()


def test_random_byte_mutations_of_the_datagram_stream_never_escape_or_exceed_the_limits():
    rng = np.random.default_rng(7)
    rig = fi.Rig(StubRetargeter(), seed=7)
    try:
        rig.run_sane(1.0)
        for _ in range(300):
            data, address = rig.owner_datagram()
            mutated = bytearray(data)
            for _ in range(int(rng.integers(1, 5))):
                mutated[int(rng.integers(0, len(mutated)))] = int(rng.integers(0, 256))
            cut = int(rng.integers(0, len(mutated) + 1)) if rng.random() < 0.2 else len(mutated)
            rig.tick([(bytes(mutated[:cut]), address), (rng.bytes(int(rng.integers(0, 400))), ("noise", 9))])
        assert rig.run_sane(2.0) > 0  # follows again
        assert rig.escapes == 0 and rig.beyond == 0
    finally:
        rig.close()


def test_robot_and_can_campaigns():
    robot = fi.robot_campaign(steps=100, seed=1)
    assert (robot.obeyed, robot.escapes, robot.beyond_limits) == (0, 0, 0) and robot.faults > 0
    assert robot.notes["largest hand step (rad)"] <= robot.notes["step limit (rad)"] + 1e-9
    # A generous deadline: the suite shares loaded cores, where a starved device thread reads as lost replies.
    can = fi.can_campaign(steps=60, loss=0.05, seed=2, channel="fuzz-can", timeout_s=0.25)
    assert can.escapes == 0 and can.beyond_limits == 0 and can.notes["replies the device lost"] > 0
