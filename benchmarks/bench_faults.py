"""Fault injection over the whole chain -> docs/bench-faults.md (+ docs/bench-faults.json).

Campaigns of `lerobot_anydexrt.fault_injection`: the live glove stream (a second sender, valid-CRC garbage,
forged datagrams with a key), the safety pipeline (NaN / zero-quaternion wrist, retargeter exceptions and
NaN joints), the robot's own step limit (limit-to-limit, NaN, inf, 1e6 actions), CAN reply loss, a
`lerobot-record` SIGKILLed during episode 2 then `anydexrt recover`, and the dataset tools on NaN / inf /
1e6 glove samples. The teleoperator runs the embedded default retargeter (built once if missing).

    .venv/bin/python benchmarks/bench_faults.py --bursts 5 --out docs/bench-faults.md
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

from lerobot_anydexrt import fault_injection as fi

COLUMNS = [
    ("tried", "inputs tried"),
    ("faults", "faults counted"),
    ("obeyed", "bad inputs that reached the robot"),
    ("freezes", "freezes"),
    ("escapes", "escapes / sessions ended"),
    ("beyond_limits", "beyond limits / non-finite written / joints left on"),
]


def run(bursts: int, steps: int, kills: int) -> list[fi.CampaignResult]:
    results = fi.teleop_campaigns(lambda: None, bursts=bursts)  # None: the teleoperator's default retargeter
    results.append(fi.robot_campaign(steps))
    results.append(fi.can_campaign(steps))
    with tempfile.TemporaryDirectory(prefix="bench-faults-") as tmp:
        results.append(fi.recording_campaign(Path(tmp) / "rec", runs=kills))
        results.append(fi.dataset_campaign(Path(tmp) / "tools"))
    return results


def report(results: list[fi.CampaignResult], command: str, load: tuple[float, float], seconds: float) -> str:
    lines = [
        "# Fault injection: hostile and faulty inputs",
        "",
        f"Command: `{command}`",
        "",
        f"Machine: {platform.machine()}, {os.cpu_count()} CPU cores visible, {platform.platform()}, "
        f"Python {platform.python_version()}. Date: {datetime.date.today().isoformat()}; {seconds:.0f} s wall; "
        f"1-minute load average {load[0]:.2f} before, {load[1]:.2f} after (shared cores).",
        "",
        "Teleoperator campaigns: engaged on the simulated operator's live datagram stream (virtual clock, "
        f"{fi.FPS:.0f} Hz), then per burst {fi.FAULT_S:.0f} s of the fault and {fi.RECOVER_S:.0f} s of the sane "
        "stream; a *freeze* is a burst after which the hand command never moved again. *Bad inputs that reached "
        "the robot*: ticks whose hand target "
        "was retargeted from a hostile or garbage datagram (glove), a robot step beyond its limit (robot), finished "
        "episodes lost (recording). The last column: commands sent beyond the joint limits or non-finite (teleop, "
        "robot), joints left enabled after close (CAN), non-finite values the tools wrote (dataset tools).",
        "",
        "| category | inputs | " + " | ".join(title for _, title in COLUMNS) + " | detail |",
        "|---|---|" + "---|" * len(COLUMNS) + "---|",
    ]
    for r in results:
        detail = ", ".join(f"{k}: {v}" for k, v in r.notes.items())
        values = " | ".join(str(getattr(r, name)) for name, _ in COLUMNS)
        lines.append(f"| {r.category} | {r.inputs} | {values} | {detail} |")
    lines += [
        "",
        "CAN: *faults counted* are the replies the driver asked for again; a session ended by the loss would show "
        "in *escapes*. Dataset tools: *faults counted* are the refusals without `--repair-glove`; the repaired copies "
        "hold the episode's last good glove sample (`datasets/validation.py`).",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bursts", type=int, default=5, help="fault bursts per teleoperator campaign")
    parser.add_argument("--steps", type=int, default=1000, help="robot actions / CAN rounds")
    parser.add_argument("--kills", type=int, default=1, help="lerobot-record sessions to SIGKILL")
    parser.add_argument("--out", type=Path, default=None, help="write the Markdown page here (and .json beside it)")
    args = parser.parse_args()
    load_before, started = os.getloadavg()[0], time.time()
    results = run(args.bursts, args.steps, args.kills)
    command = " ".join([".venv/bin/python", *sys.argv])
    text = report(results, command, (load_before, os.getloadavg()[0]), time.time() - started)
    print(text)
    if args.out:
        args.out.write_text(text)
        payload = {
            "command": command,
            "date": datetime.date.today().isoformat(),
            "results": [r.as_dict() for r in results],
        }
        args.out.with_suffix(".json").write_text(json.dumps(payload, indent=2))


if __name__ == "__main__":
    main()
