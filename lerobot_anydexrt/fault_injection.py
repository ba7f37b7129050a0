"""Fault injection against the whole chain: live glove stream -> teleoperator -> safety -> robot -> CAN hand.

Each campaign drives the real components on a virtual clock with one kind of hostile or faulty input and
counts what matters: inputs tried, faults counted, bad inputs that reached the robot as a command
(`obeyed`), freezes (the hand never follows again once inputs are sane), exceptions that escaped
`get_action` / `send_action`, and commands beyond the joint limits or the step limit. Campaigns are
seeded; `benchmarks/bench_faults.py` runs them large and writes `docs/bench-faults.md`, the test suite
runs them small (`tests/test_fault_injection.py`).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features

FPS = 100.0
FAULT_S = 1.0  # how long each burst of faults lasts
RECOVER_S = 3.0  # how long the hand has to follow again afterwards
HOSTILE_SEQ = 1 << 24  # a hostile sender numbers its datagrams from here (the owner's stay below)


@dataclass
class CampaignResult:
    category: str
    inputs: str
    tried: int = 0
    faults: int = 0
    obeyed: int = 0
    freezes: int = 0
    escapes: int = 0
    beyond_limits: int = 0
    notes: dict[str, Any] = field(default_factory=dict)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


class Rig:
    """A connected teleoperator (live glove fed by hand, sim tracker) and mock robot on one virtual clock."""

    def __init__(self, retargeter: Any = None, key: bytes | None = None, seed: int = 0) -> None:
        from lerobot_anydexrt.calibration.sim import VirtualClock
        from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig
        from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig
        from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.live import LiveGlove
        from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.sim import SimGlove

        self.clock = VirtualClock(1.0)
        self.teleop = AnyDexRTManus(
            AnyDexRTManusConfig(id="faults", glove="sim", tracker="sim", seed=seed, default_retargeter=True)
        )
        self.teleop.clock = self.clock
        if retargeter is not None:
            self.teleop.retargeter = retargeter
        self.teleop.connect()
        self.teleop.glove.stop()
        self.glove = LiveGlove(0, faults=self.teleop.faults, clock=self.clock, key=key)  # fed, never started
        self.teleop.glove = self.glove
        self.operator = SimGlove(rate=FPS, seed=seed, clock=self.clock)
        self.operator.start()
        self.robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="faults"))
        self.robot._clock = self.robot.arm._clock = self.robot.hand._clock = self.clock
        self.robot.connect()
        self.key, self.session, self.seq = key, 1, 0
        self.lower, self.upper = np.asarray(self.robot.hand_model.lower), np.asarray(self.robot.hand_model.upper)
        self.hand_keys = features.hand_action_keys(self.robot.hand_model)
        self.escapes = self.beyond = 0
        self.bad_seqs: set[int] = set()  # sequence numbers of hostile or garbage datagrams

    def close(self) -> None:
        self.robot.disconnect()
        self.teleop.disconnect()

    def owner_datagram(self, points: np.ndarray | None = None) -> tuple[bytes, Any]:
        from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.protocol import encode

        frame = self.operator.latest()
        self.seq += 1
        pts = frame.points if points is None else points
        return encode(pts, session=self.session, seq=self.seq, source_time=self.clock(), key=self.key), ("owner", 1)

    def tick(self, datagrams: list[tuple[bytes, Any]]) -> np.ndarray | None:
        """Deliver `datagrams`, run one control step through the robot; the hand command sent (None: escaped)."""
        for data, address in datagrams:
            self.glove._ingest(data, self.clock(), address)
        try:
            action = self.teleop.get_action()
            sent = self.robot.send_action(action)
        except Exception:  # what the campaigns count: nothing may escape
            self.escapes += 1
            self.clock.sleep(1.0 / FPS)
            return None
        q = np.array([sent[k] for k in self.hand_keys])
        if not (np.all(np.isfinite(q)) and np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9)):
            self.beyond += 1
        self.clock.sleep(1.0 / FPS)
        return q

    def obeyed_bad(self) -> bool:
        """Whether this tick's hand target was retargeted from a hostile or garbage datagram."""
        return self.teleop._hand_target is not None and self.teleop._last_seq in self.bad_seqs

    def run_sane(self, seconds: float) -> int:
        """Ticks of the owner's normal stream; returns how many moved the hand command."""
        moved, before = 0, None
        for _ in range(int(seconds * FPS)):
            q = self.tick([self.owner_datagram()])
            if q is not None and before is not None and np.max(np.abs(q - before)) > 1e-6:
                moved += 1
            before = q
        return moved


def _campaign(
    category: str,
    inputs: str,
    bursts: int,
    inject: Callable[[Rig, np.random.Generator], tuple[list[tuple[bytes, Any]], int]],
    fault_kinds: tuple[str, ...],
    make_rig: Callable[[], Rig],
    seed: int,
    setup: Callable[[Rig], Callable[[], None]] | None = None,
) -> CampaignResult:
    """`bursts` rounds of: sane stream, FAULT_S of `inject` per tick (with `setup` undone after), then sane again."""
    result = CampaignResult(category, inputs)
    rng = np.random.default_rng(seed)
    rig = make_rig()
    try:
        rig.run_sane(1.5)  # engaged
        for _ in range(bursts):
            undo = setup(rig) if setup else None
            for _ in range(int(FAULT_S * FPS)):
                datagrams, bad = inject(rig, rng)
                result.tried += bad
                rig.tick(datagrams)
                result.obeyed += rig.obeyed_bad()
            if undo:
                undo()
            if rig.run_sane(RECOVER_S) == 0:
                result.freezes += 1
        counts = rig.teleop.faults.counts()
        result.faults = sum(v for k, v in counts.items() if k.startswith(fault_kinds))
        result.escapes, result.beyond_limits = rig.escapes, rig.beyond
        result.notes = {k: v for k, v in counts.items() if k.startswith(fault_kinds)}
    finally:
        rig.close()
    return result


Injected = tuple[list[tuple[bytes, Any]], int]  # this tick's datagrams, and how many of them are bad


def _hostile_sender(rig: Rig, rng: np.random.Generator) -> Injected:
    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.protocol import encode

    pts = rig.operator.latest().points[::-1].copy()  # a plausible hand in another pose
    out = [rig.owner_datagram()]
    for k in range(10):
        session = int(rng.integers(0, 1 << 32)) if k % 2 else rig.session  # new sessions and the owner's
        seq = HOSTILE_SEQ + int(rng.integers(0, 1 << 30))
        rig.bad_seqs.add(seq)
        data = encode(pts, session=session, seq=seq, source_time=rig.clock())
        out.append((data, ("hostile", int(rng.integers(1, 65535)))))
    return out, 10


def _owner_garbage(rig: Rig, rng: np.random.Generator) -> Injected:
    """A buggy client on the owner's own address and session: valid CRC (and signature), garbage points."""
    n = 21 if rng.random() < 0.5 else 5
    kind = rng.integers(0, 3)
    pts = np.zeros((n, 3)) if kind == 0 else rng.uniform(-0.44, 0.44, (n, 3))
    if kind == 2:
        pts = np.full((n, 3), rng.choice([-0.44, 0.44]))
    data = rig.owner_datagram(pts)
    rig.bad_seqs.add(rig.seq)
    return [data], 1


def _forged(rig: Rig, rng: np.random.Generator) -> Injected:
    from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.protocol import encode

    pts = rig.operator.latest().points[::-1].copy()
    out = []
    for key in (None, b"not-the-glove-key-000"):
        rig.seq += 1
        rig.bad_seqs.add(rig.seq)
        out.append((encode(pts, session=rig.session, seq=rig.seq, source_time=rig.clock(), key=key), ("owner", 1)))
    return [*out, rig.owner_datagram()], 2


def _bad_wrist(rig: Rig) -> Callable[[], None]:
    tracker = rig.teleop.tracker
    latest = tracker.latest
    poses = [np.full(7, np.nan), np.array([0.0, 0, 1, 0, 0, 0, 0]), np.array([1.0, 0, 0, np.inf, 0, 0, 0])]
    counter = iter(range(1 << 30))

    def bad():
        sample = latest()
        if sample is None:
            return None
        return type(sample)(sample.host_time, poses[next(counter) % len(poses)])

    tracker.latest = bad
    return lambda: setattr(tracker, "latest", latest)


def _retargeter_fault(kind: str) -> Callable[[Rig], Callable[[], None]]:
    def setup(rig: Rig) -> Callable[[], None]:
        r = rig.teleop.retargeter
        original = r.retarget
        errors = [IndexError("index out of bounds"), ZeroDivisionError(), RuntimeError("boom"), ValueError("x")]
        counter = iter(range(1 << 30))

        def broken(tips):
            k = next(counter)
            if kind == "nan":
                return np.full(len(rig.lower), np.nan)
            raise errors[k % len(errors)]

        r.retarget = broken
        return lambda: setattr(r, "retarget", original)

    return setup


def _owner_only(rig: Rig, rng: np.random.Generator) -> Injected:
    return [rig.owner_datagram()], 1  # the fault is in the tracker or the retargeter (`setup`)


def teleop_campaigns(make_retargeter: Callable[[], Any], bursts: int = 3, seed: int = 0) -> list[CampaignResult]:
    """Every teleoperator-side campaign with retargeters from `make_retargeter` (a fresh rig each)."""
    logging.getLogger("lerobot_anydexrt.teleop").setLevel(logging.ERROR)
    key = b"fault-injection-glove-key-0123456789"
    rig = lambda k=None: Rig(make_retargeter(), key=k, seed=seed)  # noqa: E731
    glove = ("glove.",)
    return [
        _campaign(
            "live glove",
            "a second sender: 10 valid, plausible datagrams per tick, new session ids and the owner's",
            bursts,
            _hostile_sender,
            glove,
            rig,
            seed,
        ),
        _campaign(
            "live glove",
            "valid-CRC garbage from the owner: all zeros, uniform +-0.44 m, constant +-0.44 m (21 and 5 points)",
            bursts,
            _owner_garbage,
            glove,
            rig,
            seed,
        ),
        _campaign(
            "live glove",
            "with a key: unsigned and wrongly signed datagrams (2 per tick)",
            bursts,
            _forged,
            glove,
            lambda: rig(key),
            seed,
        ),
        _campaign(
            "safety",
            "wrist pose NaN / zero quaternion / inf, every tick",
            bursts,
            _owner_only,
            ("safety.input", "teleop.error"),
            rig,
            seed,
            _bad_wrist,
        ),
        _campaign(
            "safety",
            "retargeter raises IndexError / ZeroDivisionError / RuntimeError / ValueError, every frame",
            bursts,
            _owner_only,
            ("retarget.", "teleop.error"),
            rig,
            seed,
            _retargeter_fault("raise"),
        ),
        _campaign(
            "safety",
            "retargeter returns NaN joints, every frame",
            bursts,
            _owner_only,
            ("retarget.", "safety.input", "teleop.error"),
            rig,
            seed,
            _retargeter_fault("nan"),
        ),
    ]


def robot_campaign(steps: int = 300, seed: int = 0, fps: float = 30.0) -> CampaignResult:
    """Actions a replay or a policy could send: lower <-> upper limit jumps, NaN, inf, 1e6, at `fps`."""
    from lerobot_anydexrt.calibration.sim import VirtualClock
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig

    result = CampaignResult("robot", f"{steps} actions at {fps:.0f} Hz: limit-to-limit jumps, NaN, inf, 1e6")
    clock = VirtualClock(1.0)
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="faults"))
    robot._clock = robot.arm._clock = robot.hand._clock = clock
    robot.connect()
    rng = np.random.default_rng(seed)
    keys = features.hand_action_keys(robot.hand_model)
    lower, upper = np.asarray(robot.hand_model.lower), np.asarray(robot.hand_model.upper)
    home = robot.get_observation()
    limit = robot.config.max_hand_joint_vel / fps
    previous, worst = np.array([home[k] for k in keys]), 0.0
    try:
        for step in range(steps):
            q = upper if step % 2 else lower
            q = q.copy()
            bad = rng.random(len(q)) < 0.1
            q[bad] = rng.choice([np.nan, np.inf, -np.inf, 1e6, -1e6], bad.sum())
            action = {k: home[k] for k in features.arm_action_keys()} | dict(zip(keys, q.tolist(), strict=True))
            clock.sleep(1.0 / fps)
            result.tried += 1
            try:
                sent = robot.send_action(action)
            except Exception:
                result.escapes += 1
                continue
            got = np.array([sent[k] for k in keys])
            if not (np.all(np.isfinite(got)) and np.all(got >= lower) and np.all(got <= upper)):
                result.beyond_limits += 1
            worst = max(worst, float(np.max(np.abs(got - previous))))
            result.obeyed += int(np.max(np.abs(got - previous)) > limit + 1e-9)
            previous = got
        result.faults = robot.faults.count("action.nonfinite")
    finally:
        robot.disconnect()
    result.notes = {"largest hand step (rad)": round(worst, 4), "step limit (rad)": round(limit, 4)}
    return result


def can_campaign(
    steps: int = 300, loss: float = 0.05, seed: int = 0, channel: str = "faults-can", timeout_s: float = 0.05
) -> CampaignResult:
    """A CAN hand session with `loss` of its replies lost at random: sessions ended, retries, joints left on
    (`timeout_s`: the driver's deadline, default the robot's `can_timeout_s`)."""
    import can

    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_driver import CanHand
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.hand.can_sim import SimulatedCanHand

    names, nodes = [f"j{i}" for i in range(20)], list(range(1, 21))
    lower, upper = np.full(20, -1.0), np.full(20, 1.0)
    result = CampaignResult("CAN", f"{steps} send+read rounds of a 20-joint hand, {100 * loss:.0f} % replies lost")
    device = SimulatedCanHand(channel, nodes, lower, upper, np.zeros(20), time_constant_s=0.01)
    device.start()
    # The robot's default retries; on loaded cores a slow answer is a lost one too.
    hand = CanHand(lambda: can.Bus(interface="virtual", channel=channel), names, nodes, timeout_s=timeout_s)
    try:
        hand.connect()
        device.set_reply_loss(loss, seed)
        for step in range(steps):
            result.tried += 1
            try:
                hand.send(np.full(20, 0.5 * np.sin(step / 20)))
                hand.read()
            except Exception:
                result.escapes += 1  # a session the loss ended
                break
        try:
            hand.close()
        except Exception:
            result.escapes += 1  # a disable that failed
    finally:
        device.close()
    result.faults = hand.lost_replies
    result.notes = {"replies the device lost": device.replies_dropped, "joints left enabled": sum(device.enabled())}
    result.beyond_limits = sum(device.enabled())
    return result


def synthetic_recording(root: Any, glove_fault: float | None = None, state_fault: float | None = None) -> Any:
    """A 2-episode x 40-frame recording in the plugin's layout (Wuji); `glove_fault` / `state_fault`: a value
    written into 30 frames of episode 1's glove slots / first robot slot."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.datasets.local import video_backend
    from lerobot_anydexrt.hands import load_hand

    hand = load_hand("wuji")
    action_names = features.action_keys(hand) + features.operator_keys()
    state_names = list(features.observation_features(hand))
    feats = {
        "action": {"dtype": "float32", "shape": (len(action_names),), "names": action_names},
        "observation.state": {"dtype": "float32", "shape": (len(state_names),), "names": state_names},
    }
    ds = LeRobotDataset.create(
        "local/tools",
        30,
        feats,
        root=root,
        robot_type="anydexrt_flexiv_wuji",
        use_videos=False,
        video_backend=video_backend(),
    )
    rng = np.random.default_rng(0)
    glove = [action_names.index(k) for k in features.glove_keys()]
    palm = action_names.index(features.PALM_KEY)
    for episode in range(2):
        for k in range(40):
            state = rng.uniform(-0.1, 0.1, len(state_names)).astype(np.float32)
            action = rng.uniform(-0.1, 0.1, len(action_names)).astype(np.float32)
            action[palm] = 0.09  # one operator
            if episode == 1 and 5 <= k < 35:
                if glove_fault is not None:
                    action[glove] = glove_fault
                if state_fault is not None:
                    state[0] = state_fault
            ds.add_frame({"action": action, "observation.state": state, "task": "t"})
        ds.save_episode()
    ds.finalize()
    return root


def plain_copy(src: Any, out: Any, repair_glove: bool = False) -> int:
    """The recording copied as it is (bad glove samples refused or held), through the tools' atomic writer."""
    from lerobot_anydexrt.datasets import copying

    rec = copying.read_recording(src, repair_glove=repair_glove)
    actions = rec.columns["action"]
    return copying.write_copy(
        rec, out, "local/copy", copying.dataset_features(rec), lambda i: {"action": actions[i]}, progress=False
    )


def dataset_campaign(workdir: Any, reretarget: bool = True) -> CampaignResult:
    """NaN, inf and 1e6 in 30 frames of a recording's glove stream through the dataset copy and reretarget:
    refused without --repair-glove, repaired with it; counts the non-finite values the tools wrote."""
    from pathlib import Path

    from lerobot_anydexrt.datasets.local import DatasetError, open_local
    from lerobot_anydexrt.datasets.reretarget import reretarget_dataset

    tools = {"copy": lambda src, out, repair: plain_copy(src, out, repair)}
    if reretarget:
        tools["reretarget"] = lambda src, out, repair: reretarget_dataset(
            src, "wuji", out, progress=False, repair_glove=repair
        )
    result = CampaignResult("dataset tools", f"NaN / inf / 1e6 in 30 glove frames, through {' and '.join(tools)}")
    refused = written = 0
    workdir = Path(workdir)
    for i, value in enumerate((np.nan, np.inf, 1e6)):
        src = synthetic_recording(workdir / f"src{i}", glove_fault=value)
        for name, tool in tools.items():
            result.tried += 2
            try:
                tool(src, workdir / f"{name}{i}-refused", False)
            except DatasetError:
                refused += 1
            out = workdir / f"{name}{i}"
            tool(src, out, True)
            table = open_local(out).hf_dataset.with_format("numpy")
            for column in table.column_names:
                values = np.asarray(table[column])
                if np.issubdtype(values.dtype, np.floating):
                    written += int((~np.isfinite(values)).sum())
            stats = (out / "meta" / "stats.json").read_text()
            written += stats.count("NaN") + stats.count("Infinity")
    result.faults, result.beyond_limits = refused, written
    result.notes = {"refused without --repair-glove": refused, "non-finite values written": written}
    return result


def kill_during_episode(root: Any, episode: int = 2, after_s: float = 1.0, timeout_s: float = 900.0) -> dict[str, Any]:
    """Run `lerobot-record` (mock robot, simulated glove, sim camera) into `root` and SIGKILL it `after_s` into
    episode `episode` (1-based); returns its `meta/info.json` as the kill left it."""
    import json
    import signal
    import subprocess
    import time
    from pathlib import Path

    from lerobot_anydexrt.teleoperators.anydexrt_manus.demo_record import record_command

    info_path = Path(root) / "meta" / "info.json"
    proc = subprocess.Popen(
        record_command(Path(root), episodes=episode + 1, episode_s=3.0, fps=30, reset_s=0.2),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + timeout_s
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                if json.loads(info_path.read_text())["total_episodes"] >= episode - 1:
                    break
            except (OSError, ValueError, KeyError):
                pass
            time.sleep(0.05)
        time.sleep(after_s)
        if proc.poll() is not None:
            raise RuntimeError("lerobot-record ended before it could be killed")
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    return json.loads(info_path.read_text())


def recording_campaign(workdir: Any, runs: int = 1) -> CampaignResult:
    """`runs` lerobot-record sessions SIGKILLed 1 s into episode 2, then `anydexrt recover`: finished episodes lost."""
    from pathlib import Path

    from lerobot_anydexrt.datasets.local import open_local
    from lerobot_anydexrt.datasets.recover import recover_dataset

    result = CampaignResult("recording", "lerobot-record SIGKILLed 1 s into episode 2, then `anydexrt recover`")
    lost = finished = 0
    for run in range(runs):
        root = Path(workdir) / f"kill{run}"
        info = kill_during_episode(root)
        finished += info["total_episodes"]
        recover_dataset(root)
        lost += info["total_episodes"] - open_local(root).num_episodes
        result.tried += 1
    result.obeyed = lost
    result.notes = {"finished episodes before the kill": finished, "finished episodes lost": lost}
    return result
