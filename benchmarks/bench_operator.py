"""Simulated-operator data: time to write 20k samples of five operators -> docs/bench-operator.md.

Each operator's file is written by `anydexrt operator` itself (its `main`, in this process, so the
interpreter start and imports are left out): trajectory sampler, MANUS-like glove, 4000 samples each.
Target (issue 2): 20k samples in under 10 s on 2 cores. The labelled pinch set, whose poses are solved by
least squares, is timed beside it for information. Wall and CPU time are both given: the machine may be
shared, and CPU time shows the cost free of other load.

    .venv/bin/python benchmarks/bench_operator.py [--n 20000] [--operators 5] [--out docs/bench-operator.md]
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 10.0


def _timed(fn):
    wall, cpu = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - wall, time.process_time() - cpu


def _write(out_dir: Path, operator: int, n: int, sampler: str) -> None:
    from lerobot_anydexrt.cli import main

    path = out_dir / f"{sampler}-{operator}.npz"
    args = [
        "operator",
        "--out",
        str(path),
        "--n",
        str(n),
        "--seed",
        "0",
        "--operator",
        str(operator),
        "--sampler",
        sampler,
    ]
    if main(args) != 0:
        raise SystemExit(f"anydexrt {' '.join(args)} failed")


def run(n: int, operators: int, pinch_n: int) -> dict:
    import lerobot_anydexrt.cli.operator  # noqa: F401  imports outside the timing
    from lerobot_anydexrt.human.data import load_human

    per_operator = n // operators
    with tempfile.TemporaryDirectory(prefix="bench-operator-") as tmp:
        out = Path(tmp)
        wall, cpu = _timed(lambda: [_write(out, k, per_operator, "trajectory") for k in range(operators)])
        written = sum(len(load_human(out / f"trajectory-{k}.npz")) for k in range(operators))
        size_mb = sum(p.stat().st_size for p in out.glob("trajectory-*.npz")) / 1e6
        pinch_wall, pinch_cpu = _timed(lambda: _write(out, 0, pinch_n, "pinch"))
    return dict(
        written=written,
        operators=operators,
        wall=wall,
        cpu=cpu,
        size_mb=size_mb,
        pinch_n=pinch_n,
        pinch_wall=pinch_wall,
        pinch_cpu=pinch_cpu,
    )


def report(r: dict, command: str) -> str:
    import numpy

    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    ok = r["wall"] < TARGET_S
    return "\n".join(
        [
            "# Simulated operator: writing human data",
            "",
            f"`anydexrt operator` (trajectory sampler at 120 Hz, glove preset `manus`, seed 0), {r['operators']} "
            f"operators of {r['written'] // r['operators']:,} samples each: fingertips, keypoints, frames, labels, "
            "true fingertips, timestamps, written to `.npz` (read back afterwards, untimed, to check the count).",
            "",
            "| job | samples | wall (s) | CPU (s) | target |",
            "|---|---|---|---|---|",
            f"| {r['operators']} operators, trajectory | {r['written']:,} | {r['wall']:.2f} | {r['cpu']:.2f} | "
            f"< {TARGET_S:g} s: {'met' if ok else 'MISSED'} |",
            f"| labelled pinch set (half pinches solved by least squares), 1 operator | {r['pinch_n']:,} | "
            f"{r['pinch_wall']:.2f} | {r['pinch_cpu']:.2f} | - |",
            "",
            f"Files: {r['size_mb']:.1f} MB for the {r['written']:,} trajectory samples (float32).",
            "",
            f"- command: `{command}`",
            f"- machine: {platform.platform()}, {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
            f"numpy {numpy.__version__}, Python {platform.python_version()}",
            f"- load average at the end of the run: {load:.2f} (other jobs share these cores)",
            f"- date: {datetime.datetime.now().astimezone().isoformat(timespec='seconds')}",
            "",
        ]
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20_000, help="trajectory samples in all (default 20000)")
    parser.add_argument("--operators", type=int, default=5, help="operators sharing them (default 5)")
    parser.add_argument("--pinch-n", type=int, default=2000, help="samples of the timed pinch set (default 2000)")
    parser.add_argument("--out", type=Path, default=Path("docs/bench-operator.md"), help="Markdown report to write")
    args = parser.parse_args()
    python = os.path.relpath(sys.executable) if sys.executable.startswith(os.getcwd()) else sys.executable
    result = run(args.n, args.operators, args.pinch_n)
    args.out.write_text(report(result, " ".join([python, *sys.argv])))
    print(f"{result['written']} samples in {result['wall']:.2f} s wall ({result['cpu']:.2f} s CPU); wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
