"""Teleop loop timing at 100 Hz with retargeting in the loop -> docs/bench-teleop.md.

Two measurements. (1) `lerobot-record` itself at `--dataset.fps=100`: one episode of `--record-seconds`
on embedded defaults (no camera) per configuration, one after the other in the same run: the robot's
default prompt wake-ups on and off (`--robot.prompt_wakeups`, wakeups.py), and for one hand the
teleoperator's `--teleop.inference_threads=0` (the BLAS / OpenMP libraries' own thread counts) beside its
default 1; the frames kept in the written dataset against fps x seconds, and LeRobot's "running slower"
warnings. OMP_NUM_THREADS is removed from the scripts' environment, so only the plugin's own settings act.
(2) The loop by hand, timed per part (LeRobot's record loop without the dataset): robot observation,
`teleop.get_action()` (glove frame -> AnyDexRT retargeting -> safety pipeline), `robot.send_action()`,
LeRobot's `precise_sleep` to the period. Embedded defaults: sim glove (100 Hz, `manus` error model), sim
tracker, mock arm, mock Wuji hand, the cached default retargeter (built first if missing, outside the
timing). The 1-minute load average is written before and after: on shared cores it explains the tail.
`--hands both` times the two-handed devices (`anydexrt_bi_manus` -> `anydexrt_bi_flexiv_wuji`: two gloves,
two retargeters, two safety pipelines, two arms and hands), `--hands left` the left hand.

    .venv/bin/python benchmarks/bench_teleop_loop.py --hands right both --seconds 30 --record-seconds 10 \
        --out docs/bench-teleop.md
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HANDS = ("right", "left", "both")


def devices(hands: str):
    """The teleoperator and robot of `hands` (right, left or both), with their default settings."""
    if hands == "both":
        from lerobot_anydexrt.robots.anydexrt_bi_flexiv_wuji import AnyDexRTBiFlexivWuji, AnyDexRTBiFlexivWujiConfig
        from lerobot_anydexrt.teleoperators.anydexrt_bi_manus import AnyDexRTBiManus, AnyDexRTBiManusConfig

        return AnyDexRTBiManus(AnyDexRTBiManusConfig(id="bench", default_retargeter=True)), AnyDexRTBiFlexivWuji(
            AnyDexRTBiFlexivWujiConfig(id="bench")
        )
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig
    from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig

    return AnyDexRTManus(AnyDexRTManusConfig(id="bench", side=hands, default_retargeter=True)), AnyDexRTFlexivWuji(
        AnyDexRTFlexivWujiConfig(id="bench", side=hands)
    )


def engaged(teleop) -> bool:
    """Every hand of the teleoperator engaged."""
    parts = (teleop.left_arm, teleop.right_arm) if hasattr(teleop, "left_arm") else (teleop,)
    return all(part.state.value == "engaged" for part in parts)


def run(seconds: float, fps: float, hands: str = "right") -> dict[str, np.ndarray]:
    from lerobot.utils.robot_utils import precise_sleep

    from lerobot_anydexrt import sides

    teleop, robot = devices(hands)
    teleop.connect()  # loads (or first builds) the default retargeter, before any timing
    robot.connect()
    period, compute, obs_t, action_t, send_t, engaged_steps = [], [], [], [], [], []
    try:
        interval = 1.0 / fps
        last = None
        end = time.perf_counter() + seconds
        while time.perf_counter() < end:
            start = time.perf_counter()
            if last is not None:
                period.append(start - last)
            last = start
            robot.get_observation()
            t0 = time.perf_counter()
            action = teleop.get_action()
            t1 = time.perf_counter()
            robot.send_action(action)
            t2 = time.perf_counter()
            obs_t.append(t0 - start)
            action_t.append(t1 - t0)
            send_t.append(t2 - t1)
            engaged_steps.append(engaged(teleop))
            compute.append(time.perf_counter() - start)
            precise_sleep(max(interval - (time.perf_counter() - start), 0.0))
    finally:
        robot.disconnect()
        teleop.disconnect()
        sides.release(robot)
    return {
        "period": np.array(period),
        "compute": np.array(compute),
        "get_observation": np.array(obs_t),
        "get_action": np.array(action_t),
        "send_action": np.array(send_t),
        "engaged": np.array(engaged_steps),
    }


DEVICES = {
    "right": "`anydexrt_manus` -> `anydexrt_flexiv_wuji` (right Wuji hand)",
    "left": "`anydexrt_manus` -> `anydexrt_flexiv_wuji` with `side=left` (left Wuji hand, mirrored glove)",
    "both": "`anydexrt_bi_manus` -> `anydexrt_bi_flexiv_wuji` (two gloves, retargeters, safety pipelines, arms, hands)",
}


def section(hands: str, r: dict[str, np.ndarray], seconds: float, fps: float) -> list[str]:
    ms = lambda a, q: f"{np.percentile(a, q) * 1e3:.2f}"  # noqa: E731
    # What the sleep added beyond the target period (or beyond an overrunning step's work): OS wake-up latency.
    overshoot = r["period"] - np.maximum(1.0 / fps, r["compute"][: len(r["period"])])
    rows = [
        ("loop period", r["period"]),
        ("loop work (obs + get_action + send_action)", r["compute"]),
        ("robot get_observation (mock arm + hand)", r["get_observation"]),
        ("teleop get_action (sim glove + retarget + safety)", r["get_action"]),
        ("robot send_action (limits + mock arm + hand)", r["send_action"]),
        ("sleep overshoot (period - max(target, work))", overshoot),
    ]
    return [
        f"## {hands}: {DEVICES[hands]}",
        "",
        f"Duration {seconds:.0f} s at a target of {fps:.0f} Hz ({1e3 / fps:.1f} ms); {len(r['period'])} periods "
        f"({len(r['period']) / seconds:.1f} Hz achieved); every hand engaged "
        f"{100 * r['engaged'].mean():.0f} % of steps.",
        "",
        "| quantity | median (ms) | p99 (ms) | max (ms) |",
        "|---|---|---|---|",
        *[f"| {name} | {ms(a, 50)} | {ms(a, 99)} | {np.max(a) * 1e3:.2f} |" for name, a in rows],
        "",
        f"Periods over {1.1e3 / fps:.1f} ms (a 10 % overrun): {100 * np.mean(r['period'] > 1.1 / fps):.2f} %.",
        "",
    ]


def record_args(hands: str, threads: int, wakeups: bool) -> list[str]:
    """The device flags of one `lerobot-record` configuration."""
    if hands == "both":
        args = ["--robot.type=anydexrt_bi_flexiv_wuji", "--teleop.type=anydexrt_bi_manus"]
        args += [f"--teleop.{side}.inference_threads={threads}" for side in ("left", "right")]
        return args + [f"--robot.{side}.prompt_wakeups={str(wakeups).lower()}" for side in ("left", "right")]
    return [
        "--robot.type=anydexrt_flexiv_wuji",
        "--teleop.type=anydexrt_manus",
        f"--robot.side={hands}",
        f"--teleop.side={hands}",
        f"--teleop.inference_threads={threads}",
        f"--robot.prompt_wakeups={str(wakeups).lower()}",
    ]


def record_run(hands: str, threads: int, wakeups: bool, seconds: float, fps: int) -> dict:
    """One `lerobot-record` episode of `seconds` at `fps`; frames kept, "running slower" warnings, load."""
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    from lerobot_anydexrt.teleoperators.anydexrt_manus.demo_record import lerobot_script

    env = {k: v for k, v in os.environ.items() if k != "OMP_NUM_THREADS"}
    with tempfile.TemporaryDirectory(prefix="bench-record-") as tmp:
        root = Path(tmp) / "ds"
        args = [
            lerobot_script("lerobot-record"),
            *record_args(hands, threads, wakeups),
            "--dataset.repo_id=local/bench_record",
            f"--dataset.root={root}",
            "--dataset.num_episodes=1",
            f"--dataset.episode_time_s={seconds}",
            "--dataset.reset_time_s=0",
            f"--dataset.fps={fps}",
            "--dataset.single_task=bench",
            "--dataset.push_to_hub=false",
            "--display_data=false",
            "--play_sounds=false",
        ]
        before = os.getloadavg()[0]
        out = subprocess.run(args, capture_output=True, text=True, env=env, stdin=subprocess.DEVNULL, timeout=900)
        if out.returncode != 0:
            sys.exit(f"lerobot-record failed: {out.stderr.strip().splitlines()[-1]}")
        frames = LeRobotDataset("local/bench_record", root=root).num_frames
    slower = (out.stdout + out.stderr).count("Record loop is running slower")
    return {
        "hands": hands,
        "threads": threads,
        "wakeups": wakeups,
        "frames": frames,
        "slower": slower,
        "load": (before, os.getloadavg()[0]),
    }


def record_configurations(hands: list[str]) -> list[tuple[str, int, bool]]:
    """(hands, inference threads, prompt wake-ups): the defaults and each setting changed alone."""
    runs = []
    for side in hands:
        runs += [(side, 1, True), (side, 1, False)]
        if side == hands[0]:
            runs.append((side, 0, True))
    return runs


def record_rows(runs: list[dict], seconds: float, fps: int) -> list[str]:
    expected = round(seconds * fps)
    return [
        "## Through `lerobot-record`",
        "",
        f"One episode of {seconds:g} s at `--dataset.fps={fps}` ({expected} frames due), embedded defaults, no camera; "
        "frames kept in the written dataset. Defaults: `--robot.prompt_wakeups=true`, "
        "`--teleop.inference_threads=1`.",
        "",
        "| hands | `prompt_wakeups` | `inference_threads` | frames kept | kept (%) | "
        '"running slower" warnings | load before / after |',
        "|---|---|---|---|---|---|---|",
        *[
            f"| {r['hands']} | {str(r['wakeups']).lower()} | {r['threads']} | {r['frames']} | "
            f"{100 * r['frames'] / expected:.1f} | {r['slower']} | {r['load'][0]:.2f} / {r['load'][1]:.2f} |"
            for r in runs
        ],
        "",
        "## The loop by hand, per part",
        "",
    ]


def report(
    results: dict[str, dict[str, np.ndarray]], seconds: float, fps: float, command: str, load: tuple[float, float]
) -> str:
    lines = [
        "# Teleop loop timing (100 Hz, retargeting in the loop)",
        "",
        f"Command: `{command}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores visible, {platform.platform()}, "
        f"Python {platform.python_version()}. Date: {datetime.date.today().isoformat()}.",
        f"1-minute load average: {load[0]:.2f} before, {load[1]:.2f} after (other jobs shared the cores).",
        "",
        "Loop: mock robot observation, the teleoperator's `get_action()` (sim glove, sim tracker, AnyDexRT "
        "retargeting to the Wuji hand, safety pipeline; per hand), mock robot `send_action`, `precise_sleep` to "
        "the period. Configurations run one after the other in this run.",
        "",
    ]
    for hands, r in results.items():
        lines += section(hands, r, seconds, fps)
    if "both" in results and "right" in results:
        ratio = np.median(results["both"]["compute"]) / np.median(results["right"]["compute"])
        lines += [f"Median loop work, both hands / right hand: {ratio:.2f}.", ""]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--fps", type=float, default=100.0)
    parser.add_argument("--hands", nargs="+", choices=HANDS, default=["right"], help="configurations to time")
    parser.add_argument(
        "--record-seconds", type=float, default=10.0, help="episode length of the lerobot-record runs (0: skip them)"
    )
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown report here")
    args = parser.parse_args()
    before = os.getloadavg()[0]
    results = {hands: run(args.seconds, args.fps, hands) for hands in args.hands}
    text = report(
        results, args.seconds, args.fps, " ".join([".venv/bin/python", *sys.argv]), (before, os.getloadavg()[0])
    )
    if args.record_seconds > 0:
        runs = [
            record_run(hands, threads, wakeups, args.record_seconds, int(args.fps))
            for hands, threads, wakeups in record_configurations(args.hands)
        ]
        head, sep, rest = text.partition("Loop: mock robot observation")
        text = head + "\n".join(record_rows(runs, args.record_seconds, int(args.fps))) + "\n" + sep + rest
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
