"""Hand model and sample-table timings per built-in hand -> docs/bench-hands.md.

For each hand: model load (URDF parse, chain, joint roles), table build with an empty cache
(human-like sampler, 100k samples: sampling + forward kinematics + frames + write; the library builds
on one torch thread), the cached read of the same table, and for comparison the same build on torch's
default thread count. Targets (issue 2): build < 10 s per hand on 2 cores, cached < 1 s. Wall and CPU
time are both given: the machine may be shared, and CPU time shows the cost free of other load.

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/bench_hands.py \
        [--n 100000] [--out docs/bench-hands.md]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import tempfile
import time
from functools import partial
from pathlib import Path

BUILD_TARGET_S = 10.0
CACHED_TARGET_S = 1.0


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    result = fn()
    return result, time.perf_counter() - wall, time.process_time() - cpu


def run(n: int) -> list[dict]:
    import torch

    from lerobot_anydexrt.hands import builtin_hands, load_hand
    from lerobot_anydexrt.hands.tables import build_table, sample_table

    rows = []
    for name in builtin_hands():
        hand, load_s, _ = _timed(partial(load_hand, name))
        table, build_s, build_cpu = _timed(partial(sample_table, hand, "human_like", n=n, seed=0))
        cached, read_s, read_cpu = _timed(partial(sample_table, hand, "human_like", n=n, seed=0))
        assert (cached.tips == table.tips).all()
        _, multi_s, multi_cpu = _timed(
            partial(build_table, hand, "human_like", n=n, seed=0, threads=torch.get_num_threads())
        )
        rows.append(
            dict(
                hand=name,
                dof=hand.dof,
                load=load_s,
                build=build_s,
                build_cpu=build_cpu,
                read=read_s,
                read_cpu=read_cpu,
                multi=multi_s,
                multi_cpu=multi_cpu,
            )
        )
        print(
            f"{name:8s} load {load_s:.2f} s  build {build_s:.2f} s (cpu {build_cpu:.2f})  cached {read_s:.3f} s  "
            f"build on {torch.get_num_threads()} threads {multi_s:.2f} s (cpu {multi_cpu:.2f})",
            flush=True,
        )
    return rows


def report(rows: list[dict], n: int, command: str) -> str:
    import torch

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    lines = [
        "# Hand models: sample-table build and cached load",
        "",
        f"Human-like sampler, {n:,} samples per hand (joints, fingertips, fingertip frames; float32), seed 0.",
        f"Targets: build < {BUILD_TARGET_S:g} s per hand on 2 cores, cached < {CACHED_TARGET_S:g} s.",
        "",
        f"| hand | DoF | model load (s) | build, empty cache (s wall / s CPU) | cached load (s wall / s CPU) | targets "
        f"| for comparison: build on {torch.get_num_threads()} torch threads (s wall / s CPU) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ok = r["build"] < BUILD_TARGET_S and r["read"] < CACHED_TARGET_S
        lines.append(
            f"| {r['hand']} | {r['dof']} | {r['load']:.2f} | {r['build']:.2f} / {r['build_cpu']:.2f} | "
            f"{r['read']:.3f} / {r['read_cpu']:.3f} | {'met' if ok else 'MISSED'} | {r['multi']:.2f} / "
            f"{r['multi_cpu']:.2f} |"
        )
    lines += [
        "",
        f"- command: `{command}`",
        f"- machine: {platform.platform()}, {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"torch {torch.__version__} with {torch.get_num_threads()} threads, Python {platform.python_version()}",
        f"- load average at the end of the run: {load:.2f} (other jobs share these cores)",
        f"- date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}",
        "",
    ]
    return "\n".join(lines)


def _command() -> str:
    """The command line as typed, with the hand-asset directory it used."""
    python = os.path.relpath(sys.executable) if sys.executable.startswith(os.getcwd()) else sys.executable
    hand_dir = os.environ.get("ANYDEXRT_HAND_DIR")
    return " ".join(([f"ANYDEXRT_HAND_DIR={hand_dir}"] if hand_dir else []) + [python, *sys.argv])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000, help="samples per table (default 100000)")
    parser.add_argument("--out", type=Path, default=Path("docs/bench-hands.md"), help="Markdown report to write")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench-hands-") as cache:
        os.environ["ANYDEXRT_CACHE_DIR"] = cache  # an empty cache: every first build is cold
        rows = run(args.n)
    args.out.write_text(report(rows, args.n, _command()))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
