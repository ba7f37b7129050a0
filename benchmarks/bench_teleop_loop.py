"""Teleop loop timing at 100 Hz with retargeting in the loop -> docs/bench-teleop.md.

The loop is LeRobot's record loop without the dataset: robot observation, `teleop.get_action()`
(glove frame -> AnyDexRT retargeting -> safety pipeline), `robot.send_action()`, then a precise sleep
to the 10 ms period. Embedded defaults: sim glove (100 Hz, `manus` error model), sim tracker, mock
arm, mock Wuji hand, the cached default retargeter (built first if missing, outside the timing). The
1-minute load average is written before and after: on shared cores it explains the tail.

    .venv/bin/python benchmarks/bench_teleop_loop.py --seconds 30 --out docs/bench-teleop.md
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np


def run(seconds: float, fps: float) -> dict[str, np.ndarray]:
    from lerobot.utils.robot_utils import precise_sleep

    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import AnyDexRTFlexivWuji, AnyDexRTFlexivWujiConfig
    from lerobot_anydexrt.teleoperators.anydexrt_manus import AnyDexRTManus, AnyDexRTManusConfig

    teleop = AnyDexRTManus(AnyDexRTManusConfig(default_retargeter=True, id="bench"))
    robot = AnyDexRTFlexivWuji(AnyDexRTFlexivWujiConfig(id="bench"))
    teleop.connect()  # loads (or first builds) the default retargeter, before any timing
    robot.connect()
    period, compute, obs_t, action_t, send_t, engaged = [], [], [], [], [], []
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
            engaged.append(teleop.state.value == "engaged")
            compute.append(time.perf_counter() - start)
            precise_sleep(max(interval - (time.perf_counter() - start), 0.0))
    finally:
        robot.disconnect()
        teleop.disconnect()
    return {
        "period": np.array(period),
        "compute": np.array(compute),
        "get_observation": np.array(obs_t),
        "get_action": np.array(action_t),
        "send_action": np.array(send_t),
        "engaged": np.array(engaged),
    }


def report(r: dict[str, np.ndarray], seconds: float, fps: float, command: str, load: tuple[float, float]) -> str:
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
    lines = [
        "# Teleop loop timing (100 Hz, retargeting in the loop)",
        "",
        f"Command: `{command}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores visible, {platform.platform()}, Python {platform.python_version()}.",
        f"Date: {datetime.date.today().isoformat()}. Duration {seconds:.0f} s at a target of {fps:.0f} Hz "
        f"({1e3 / fps:.1f} ms); {len(r['period'])} periods ({len(r['period']) / seconds:.1f} Hz achieved); "
        f"engaged {100 * r['engaged'].mean():.0f} % of steps.",
        f"1-minute load average: {load[0]:.2f} before, {load[1]:.2f} after (other jobs shared the cores).",
        "",
        "Loop: mock robot observation, `AnyDexRTManus.get_action()` (sim glove, sim tracker, AnyDexRT retargeting "
        "to the Wuji hand, safety pipeline), mock robot `send_action`, `precise_sleep` to the period.",
        "",
        "| quantity | median (ms) | p99 (ms) | max (ms) |",
        "|---|---|---|---|",
        *[f"| {name} | {ms(a, 50)} | {ms(a, 99)} | {np.max(a) * 1e3:.2f} |" for name, a in rows],
        "",
        f"Periods over {1.1e3 / fps:.1f} ms (a 10 % overrun): {100 * np.mean(r['period'] > 1.1 / fps):.2f} %.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--fps", type=float, default=100.0)
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown report here")
    args = parser.parse_args()
    before = os.getloadavg()[0]
    result = run(args.seconds, args.fps)
    text = report(
        result, args.seconds, args.fps, " ".join([".venv/bin/python", *sys.argv]), (before, os.getloadavg()[0])
    )
    print(text)
    if args.out:
        args.out.write_text(text)


if __name__ == "__main__":
    main()
