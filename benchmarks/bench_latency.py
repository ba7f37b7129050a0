"""Per-frame latency of `Retargeter.retarget` beside dex-retargeting's vector optimizer, same frames, one run.

Batch 1, one CPU thread (torch, OMP, MKL and OpenBLAS limited to 1 before any import), frames in
recording order through the stateful per-frame call, as in teleoperation. Reports wall-clock median and
p95 (what a control loop sees) and the thread's CPU time (what the code costs when the core is shared:
this machine usually runs other jobs), a breakdown of AnyDexRT's frame into its stages, and the ratio of
the medians. Writes docs/bench-latency.md with the command, machine, load and date.

    anydexrt operator --n 5000 --operator 0 --out op0.npz --anchors op0_anchors.npz
    anydexrt operator --n 2000 --operator 1 --seed 1 --out op1.npz
    anydexrt train --hand wuji --human op0.npz --anchors op0_anchors.npz --out wuji_artifact
    python benchmarks/bench_latency.py --artifact wuji_artifact --human op1.npz
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ[_var] = "1"
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import datetime  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

torch.set_num_threads(1)


def timed(step: Callable[[np.ndarray], object], frames: np.ndarray, repeat: int) -> tuple[np.ndarray, np.ndarray]:
    """Wall and thread-CPU microseconds of `step` on each frame, `repeat` passes in order."""
    wall, cpu = [], []
    for _ in range(repeat):
        for frame in frames:
            c, w = time.thread_time_ns(), time.perf_counter_ns()
            step(frame)
            wall.append(time.perf_counter_ns() - w)
            cpu.append(time.thread_time_ns() - c)
    return np.array(wall) / 1e3, np.array(cpu) / 1e3


def stages(ours, frames: np.ndarray) -> dict[str, float]:
    """Median thread-CPU microseconds of each stage of a frame, run in pipeline order on every frame."""
    from lerobot_anydexrt.retarget.retargeter import _check_frame

    solver = ours.solver
    names = (
        "input check",
        "mapper + classifier (FrameNet)",
        f"kd-tree query ({solver.k} nearest per finger)",
        "joints: blend of the nearest rows" if solver.k > 1 else "joints from table rows",
    )
    times = np.zeros((len(frames), len(names)))
    for i, frame in enumerate(frames):
        t0 = time.thread_time_ns()
        x = _check_frame(frame)
        t1 = time.thread_time_ns()
        mapped = ours._frame_net(x)[: ours.n_fingers]
        t2 = time.thread_time_ns()
        found = solver.tree.query(solver._shift(mapped, slice(None)), k=solver.k, sqr_dists=True)  # as solve_one does
        t3 = time.thread_time_ns()
        solver.joints_from_neighbours(*found)
        times[i] = np.diff([t0, t1, t2, t3, time.thread_time_ns()])
    out = dict(zip(names, np.median(times, axis=0) / 1e3))
    # The fixed cost of a query: the same F targets against a 100-point tree of the solver's kind.
    tiny = type(solver.tree)(solver.table_tips[:: max(1, len(solver.table_tips) // 100)])
    mapped = (ours.map_fingertips(frames) + solver._offsets).astype(solver.table_tips.dtype)
    out["(kd-tree query, 100-point tree: fixed cost)"] = float(np.median(timed(tiny.query, mapped, 1)[1]))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--artifact", required=True, help="trained artifact directory (`anydexrt train`)")
    parser.add_argument("--human", required=True, help="human data file (frames are taken in order)")
    parser.add_argument("--frames", type=int, default=500)
    parser.add_argument("--repeat", type=int, default=3, help="passes over the frames for AnyDexRT")
    parser.add_argument("--peer-frames", type=int, default=200, help="frames for dex-retargeting (milliseconds each)")
    parser.add_argument("--out", default="docs/bench-latency.md")
    args = parser.parse_args()

    from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter
    from lerobot_anydexrt.human.data import load_human
    from lerobot_anydexrt.human.hand_size import operator_palm_length
    from lerobot_anydexrt.provenance import code_fingerprint
    from lerobot_anydexrt.retarget import Retargeter

    load_start = os.getloadavg()[0]
    human = load_human(args.human)
    frames = human.fingertips[: args.frames].astype(np.float64)
    ours = Retargeter.load(args.artifact)
    if human.keypoints is not None:  # the operator's hand matched to the training hand, as in teleoperation
        ours.set_operator(operator_palm_length(human.keypoints))
    peer = OptimizationRetargeter(ours.hand, "vector", offline=False)
    ours.reset()
    ours.retarget(frames[0])  # warm caches
    ours.reset()
    w_ours, c_ours = timed(ours.retarget, frames, args.repeat)
    breakdown = stages(ours, frames)
    blended = ours.solver.config
    ours.use_solver(
        dataclasses.replace(blended, blend=1)
    )  # what the solver's blend costs: the paper's nearest sample alone
    w_nearest, c_nearest = timed(ours.retarget, frames, args.repeat)
    ours.use_solver(blended)
    w_peer, c_peer = timed(peer.step, frames[: args.peer_frames], 1)
    rows = {
        "AnyDexRT `Retargeter.retarget`": (w_ours, c_ours),
        "AnyDexRT, nearest sample only (`SolverConfig(blend=1)`)": (w_nearest, c_nearest),
        "dex-retargeting vector optimizer (`SeqRetargeting.retarget`)": (w_peer, c_peer),
    }
    ratio, ratio_cpu = np.median(w_peer) / np.median(w_ours), np.median(c_peer) / np.median(c_ours)
    verdict = "meets" if np.median(w_ours) <= 100 else "misses"
    # Frames where some pair scores above the contact refinement's onset pay for the refinement: report them apart.
    fires = np.tile(ours.contact(frames).max(-1) > ours.refinement.config.low, args.repeat)
    lines = [
        "# Per-frame retargeting latency",
        "",
        f"Command: `{' '.join([Path(sys.executable).name, *sys.argv])}`  ",
        f"Date: {datetime.date.today().isoformat()}; code fingerprint {code_fingerprint()}; machine: "
        f"{platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} logical CPUs shared with other jobs (1-minute load average {load_start:.1f} at the start, "
        f"{os.getloadavg()[0]:.1f} at the end), Python {platform.python_version()}, torch {torch.__version__}, numpy "
        f"{np.__version__}; one thread, batch 1.  ",
        f"Hand: {ours.hand.name}; artifact `{Path(args.artifact).name}` (trained, solver "
        f"{ours.solver.config.to_dict()}); {len(frames)} frames of `{Path(args.human).name}` in order (stateful, as "
        f"in teleoperation), the operator's hand scaled by {ours.operator_scale:.3f} to the training hand "
        f"(`set_operator`, folded into the first layer); solver table {ours.table.sampler} n={ours.table.n}. "
        "Artifact and frames as in the commands of the script's docstring.",
        "",
        "| method | wall median (µs) | wall p95 (µs) | thread CPU median (µs) | frames timed |",
        "|---|---|---|---|---|",
        *[
            f"| {name} | {np.median(w):.1f} | {np.percentile(w, 95):.1f} | {np.median(c):.1f} | {w.size} |"
            for name, (w, c) in rows.items()
        ],
        "",
        f"AnyDexRT is **{ratio:.0f}×** faster than dex-retargeting (ratio of wall medians; {ratio_cpu:.0f}× in "
        f"thread CPU time), same frames, same run. Target: median ≤ 100 µs per frame: this run {verdict} it "
        f"({np.median(w_ours):.0f} µs wall).",
        "",
        f"The contact refinement ran on {100 * fires.mean():.0f} % of the frames: "
        f"wall median {np.median(w_ours[fires]):.1f} µs on those, "
        f"{np.median(w_ours[~fires]):.1f} µs on the others."
        if fires.any()
        else "The contact refinement ran on none of the frames.",
        "",
        "Where AnyDexRT's frame goes (thread CPU median per stage, stages run in pipeline order):",
        "",
        "| stage | µs |",
        "|---|---|",
        *[f"| {name} | {t:.1f} |" for name, t in breakdown.items()],
        "",
        "The last row is the same query against a 100-point tree: most of a kd-tree query call is its fixed per-call "
        "cost, not the table size, which is why all fingers are answered by one stacked query.",
        "",
    ]
    Path(args.out).write_text("\n".join(lines), encoding="utf-8")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
