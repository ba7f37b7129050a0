"""Left Wuji against right Wuji: the mirror-derived left spec against Wuji's own left URDF, and a retargeter
trained for each hand on the same protocol as `bench_retargeter.py` (its `Bench`: train on simulated
operator 0, test on held-out operators 1 and 2, seed 0).

The left hand's operators wear the glove on their left hand: each recording is the simulated operator's
glove data mirrored in y (`sides.mirrored`, what a left glove reports), then taken into the right-hand
convention the way `anydexrt train` / the teleoperator take a left glove (`sides.to_shared_convention`),
and retargeted to `wuji_left` (Wuji's own left URDF, reflected by `HandModel`).

Mirror check: fingertip distance between `wuji_left_mirror` (the right URDF mirrored, `<hand>_left` of a right
spec) and Wuji's own left hand over random joint vectors drawn uniformly inside the limits, with the
same joint vector and with the abduction joints whose sign convention differs negated.

    python benchmarks/bench_left.py [--out docs/bench-left.md] [--json docs/bench-left.json]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
import bench_retargeter as br  # noqa: E402

from lerobot_anydexrt.provenance import code_fingerprint  # noqa: E402
from lerobot_anydexrt.settings import cache_dir  # noqa: E402

MIRROR_SAMPLES = 10_000


def left_glove(data):
    """What the teleoperator retargets from a left glove: the left hand's data, into the shared convention."""
    from lerobot_anydexrt.sides import mirrored, to_shared_convention

    return to_shared_convention(mirrored(data))


class LeftBench(br.Bench):
    """`Bench` whose operators wear a left glove."""

    def __init__(self, args: argparse.Namespace):
        from lerobot_anydexrt.sides import anchors_to_shared_convention, mirrored_anchors

        super().__init__(args)
        self.train_human = left_glove(self.train_human)
        self.train_anchors = anchors_to_shared_convention(mirrored_anchors(self.train_anchors))
        self.test_human = left_glove(self.test_human)
        self.test_human_unmatched = left_glove(self.test_human_unmatched)


def mirror_check(seed: int = 0) -> dict:
    """Fingertip distances (mm) of the mirror-derived left Wuji to Wuji's own left hand."""
    from lerobot_anydexrt.hands import load_hand

    real, mirror = load_hand("wuji_left"), load_hand("wuji_left_mirror")
    q = np.random.default_rng(seed).uniform(real.lower, real.upper, (MIRROR_SAMPLES, real.dof))
    # Joints whose positive direction is the other anatomical way on Wuji's left hand: a unit step moves the
    # real tip far from the mirror's unless negated.
    flipped = []
    for j in range(real.dof):
        step = real.neutral_q()[None].repeat(2, 0)
        step[:, j] += (0.2, -0.2)
        same = np.abs(real.fingertips(step[:1]) - mirror.fingertips(step[:1])).max()
        other = np.abs(real.fingertips(step[:1]) - mirror.fingertips(step[1:])).max()
        if other < same:
            flipped.append(j)
    signs = np.ones(real.dof)
    signs[flipped] = -1.0
    out = {"samples": MIRROR_SAMPLES, "flipped_joints": [real.joint_names[j] for j in flipped]}
    out["limits_equal"] = bool(np.allclose(real.lower, mirror.lower) and np.allclose(real.upper, mirror.upper))
    out["limits_equal_after_sign"] = bool(
        np.allclose(np.sort(np.stack([real.lower, real.upper]) * signs, 0), np.stack([mirror.lower, mirror.upper]))
    )
    for name, mq in (("same_q", q), ("signs_mapped", q * signs)):
        d = np.linalg.norm(real.fingertips(q) - mirror.fingertips(mq), axis=-1) * 1000
        out[name] = {"mean_mm": float(d.mean()), "p95_mm": float(np.percentile(d, 95)), "max_mm": float(d.max())}
    return out


def figures(result: dict) -> dict:
    pinch = result["pinch"]["with"]
    return {
        "mapper_gmc": result["mapper"]["gmc"],
        "mapper_lmc": result["mapper"]["lmc"],
        "e2e_gmc": result["e2e"]["gmc"],
        "e2e_lmc": result["e2e"]["lmc"],
        "on_manifold_lmc": result["on_manifold"]["lmc"],
        "pinch_success": pinch["success"],
        "pinch_median_mm": pinch["median_mm"],
        "latency_us": result["solvers"][br.DEFAULT_SOLVER]["latency_us"],
    }


ROWS = (
    ("mapper GMC", "mapper_gmc", "{:.1f}"),
    ("mapper LMC", "mapper_lmc", "{:.1f}"),
    ("end-to-end GMC", "e2e_gmc", "{:.1f}"),
    ("end-to-end LMC", "e2e_lmc", "{:.1f}"),
    ("end-to-end LMC, on-manifold directions", "on_manifold_lmc", "{:.1f}"),
    ("pinch success (true gap < 1.5 cm)", "pinch_success", "{:.2f}"),
    ("pinch median distance (mm)", "pinch_median_mm", "{:.1f}"),
    ("time per frame (us, median)", "latency_us", "{:.0f}"),
)


def report(data: dict) -> str:
    p = data["provenance"]
    right, left, mirror = data["right"], data["left"], data["mirror"]
    lines = [
        "# Left Wuji against right Wuji",
        "",
        f"Generated by `{p['command']}` on {p['date']}; machine: {p['machine']}; 1-minute load average "
        f"{p['load_start']:.1f} at the start and {p['load_end']:.1f} at the end (shared machine); git {p['git']}, "
        f"code fingerprint {p['code_fingerprint']}; {p['seconds']:.0f} s.",
        "",
        "## Retargeter quality, held-out simulated operators",
        "",
        "Protocol of [`retargeter.md`](retargeter.md) (`benchmarks/bench_retargeter.py`'s `Bench`, seed 0): trained "
        "on simulated operator 0, tested on operators 1 and 2, each size-matched to the training hand. The left "
        "row's operators wear a left glove: their recordings are mirrored in y (a left glove's data), then mirrored "
        "into the right-hand convention as the teleoperator and `anydexrt train` do, and retargeted to `wuji_left` "
        "(Wuji's own left URDF, reflected into the convention by `HandModel`).",
        "",
        "| figure | right Wuji (`wuji`) | left Wuji (`wuji_left`) | left - right |",
        "|---|---|---|---|",
    ]
    for label, key, fmt in ROWS:
        lines.append(
            f"| {label} | {fmt.format(right[key])} | {fmt.format(left[key])} | {fmt.format(left[key] - right[key])} |"
        )
    same, mapped = mirror["same_q"], mirror["signs_mapped"]
    lines += [
        "",
        "## The mirror-derived left hand against Wuji's own",
        "",
        f"`wuji_left_mirror` is `wuji` mirrored in y (`load_hand('<hand>_left')` of a hand with no left spec). Over "
        f"{mirror['samples']} joint vectors drawn uniformly inside the limits, fingertip distance to Wuji's own "
        "left hand (`wuji_left`), both in the shared convention:",
        "",
        "| joint vector | mean (mm) | p95 (mm) | max (mm) |",
        "|---|---|---|---|",
        f"| the same for both | {same['mean_mm']:.2f} | {same['p95_mm']:.2f} | {same['max_mm']:.2f} |",
        f"| {', '.join(mirror['flipped_joints'])} negated | {mapped['mean_mm']:.3f} | {mapped['p95_mm']:.3f} | "
        f"{mapped['max_mm']:.3f} |",
        "",
        "The geometry is an exact mirror, but Wuji's left hand counts those abduction joints the other way round "
        f"(joint limits equal as numbers: {mirror['limits_equal']}; equal after the sign change: "
        f"{mirror['limits_equal_after_sign']}; both true means those ranges are symmetric, so the two hands reach "
        "the same fingertips and differ only in which way a joint value turns). A mirrored "
        "spec therefore commands the right hand's joint convention: on a real left Wuji use `wuji_left`; for a "
        "hand without a left URDF, check its left hand's joint directions before driving it from a mirrored spec.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="docs/bench-left.md")
    parser.add_argument("--json", default="docs/bench-left.json")
    parser.add_argument("--cache", default=str(cache_dir() / "bench_left" / code_fingerprint()))
    args = parser.parse_args()
    started, load = time.time(), os.getloadavg()
    torch.set_num_threads(1)
    bench_args = argparse.Namespace(
        n=300, peer_n=300, train_frames=5000, test_frames=1500, f2f_frames=1000, ik_latency_frames=100,
        spread_points=200, table=100_000, steps=0,
    )  # fmt: skip
    mirror = mirror_check()
    br.log(f"mirror check: {mirror}")
    right = br.Bench(argparse.Namespace(**vars(bench_args), cache=str(Path(args.cache) / "right")))
    right_result = figures(right.result("wuji", 0, 0.0))
    left = LeftBench(argparse.Namespace(**vars(bench_args), cache=str(Path(args.cache) / "left")))
    left_result = figures(left.result("wuji_left", 0, 0.0))
    data = {
        "provenance": {
            "command": " ".join([Path(sys.executable).name, *sys.argv]),
            "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
            "machine": f"{os.cpu_count()} CPU cores ({platform.machine()}), torch {torch.__version__} on 1 thread",
            "load_start": load[0],
            "load_end": os.getloadavg()[0],
            "git": br.git_commit(),
            "code_fingerprint": code_fingerprint(),
            "seconds": time.time() - started,
        },
        "protocol": {**vars(bench_args), "seed": 0, "train_operator": 0, "test_operators": list(br.TEST_OPERATORS)},
        "right": right_result,
        "left": left_result,
        "mirror": mirror,
    }
    Path(args.json).write_text(json.dumps(data, indent=2, sort_keys=True) + "\n", encoding="utf-8")
    Path(args.out).write_text(report(data), encoding="utf-8")
    print(report(data))


if __name__ == "__main__":
    main()
