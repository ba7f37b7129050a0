"""Does the GeoRT re-implementation reproduce GeoRT's own claims? -> docs/bench-geort.md and its JSON.

GeoRT claims high global motion consistency with real coverage of the robot's fingertip space and
pinches that close. One GeoRT training per hand on the study's training set (`sizes.FULL` data), scored
at IK-step checkpoints with the benchmark's evaluation on the held-out operators; beside it the vector
optimizer (deterministic, one run) for coverage, and the robot's own fingertip extent. The page is
rendered from the JSON alone (`render`), so `--render-only` rewrites it without training.

    python -m lerobot_anydexrt.bench.geort_check --hands allegro wuji --steps 1500
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.bench import protocol
from lerobot_anydexrt.bench.sizes import FULL, BenchSize

CHECKPOINTS = (250, 500, 1000, 1500, 2000, 3000, 5000)
PAGE = "bench-geort.md"


def _scores(result: dict[str, Any]) -> dict[str, Any]:
    return {
        "e2e_gmc": result["end_to_end"]["gmc"],
        "e2e_lmc": result["end_to_end"]["lmc"],
        "mapper_gmc": result.get("mapper", {}).get("gmc"),
        "mapper_lmc": result.get("mapper", {}).get("lmc"),
        "coverage": result["coverage"],
        "pinch_success": result["pinch"]["success_rate"],
        "pinch_median_mm": result["pinch"]["median_distance_mm"],
        "mapped_extent_mm": result.get("mapped_extent_mm"),
    }


def robot_extent_mm(hand: Any) -> float:
    """The robot's fingertip extent: mean over fingers of the largest per-axis range of uniform samples."""
    from lerobot_anydexrt.hands.tables import sample_table
    from lerobot_anydexrt.retarget.evaluation import COVERAGE_SAMPLES

    tips = sample_table(hand, sampler="uniform", n=COVERAGE_SAMPLES, seed=0).tips
    return float(np.ptp(tips, axis=0).max(axis=-1).mean() * 1000)


def check_hand(name: str, steps: int, size: BenchSize, seed: int = 0) -> dict[str, Any]:
    """GeoRT at each checkpoint up to `steps`, the vector optimizer once, and the robot's extent, on `name`."""
    import torch

    from lerobot_anydexrt.baselines.geort import GeoRTConfig, train_geort
    from lerobot_anydexrt.bench.evaluate import evaluate
    from lerobot_anydexrt.bench.methods import FitContext, Fitted, method
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.settings import cache_dir

    hand = load_hand(name)
    train = protocol.training_set(size.train_frames, size.contact_poses)
    tests = protocol.size_matched(protocol.held_out_sets(size.held_out, size.eval_frames, size.pinch_frames), train)
    checkpoints = sorted({c for c in CHECKPOINTS if c < steps} | {steps})
    rows: list[dict[str, Any]] = []
    start = time.perf_counter()
    scoring = [0.0]  # seconds spent scoring checkpoints (not training)

    def score(step: int, model: Any) -> None:
        if step not in checkpoints:
            return
        began = time.perf_counter()
        fitted = Fitted(model.retarget, lambda t: model.retarget(t[None])[0], lambda: None, model.map_fingertips)
        with torch.no_grad():
            result = evaluate(fitted, hand, tests, size)
        losses = {k: float(np.mean(v[-25:])) for k, v in model.history.items()}
        scoring[0] += time.perf_counter() - began
        trained_s = time.perf_counter() - start - scoring[0]
        rows.append({"step": step, **_scores(result), "losses": losses, "train_seconds": trained_s})
        print(json.dumps({"hand": name, **rows[-1]}), flush=True)

    config = GeoRTConfig(
        steps=steps, batch=size.geort_batch, fk_epochs=size.geort_fk_epochs, fk_samples=size.geort_fk_samples, seed=seed
    )
    model = train_geort(
        hand, train.human.fingertips, config, progress=False, on_step=score, fk_dir=cache_dir() / "geort_fk"
    )
    vector = method("optimization-vector").fit(hand, train, 0, size, FitContext())
    return {
        "hand": name,
        "seed": seed,
        "robot_extent_mm": robot_extent_mm(hand),
        "fk_error_mm": model.fk_error_mm,
        "fk_steps": config.fk_steps,
        "seconds_per_ik_step": (model.train_seconds["ik"] - scoring[0]) / steps,
        "fk_seconds": model.train_seconds["fk"],
        "geort": rows,
        "vector": _scores(evaluate(vector, hand, tests, size)),
    }


def _in_worker(name: str, steps: int, size: BenchSize, seed: int, threads: int, hand_dir: Any) -> dict[str, Any]:
    import torch

    from lerobot_anydexrt.settings import set_hand_asset_dir

    torch.set_num_threads(threads)
    set_hand_asset_dir(hand_dir)
    return check_hand(name, steps, size, seed)


def _check_hands(names: list[str], steps: int, size: BenchSize, seed: int, jobs: int, threads: int) -> list[dict]:
    """`check_hand` for every hand, `jobs` processes at once (spawned: torch's thread pools do not survive fork)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    from lerobot_anydexrt.settings import hand_asset_dir

    if jobs <= 1:
        return [check_hand(n, steps, size, seed) for n in names]
    with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(_in_worker, n, steps, size, seed, threads, hand_asset_dir()) for n in names]
        return [f.result() for f in futures]


def render(data: dict[str, Any]) -> str:
    """The page, from the JSON `run` writes (nothing else)."""
    run, size = data["run"], data["size"]
    lines = [
        "# GeoRT re-implementation against GeoRT's own claims",
        "",
        f"Command: `{run['command']}`  ",
        f"Date: {run['date']}; code fingerprint {run['code_fingerprint']}; machine: {run['machine']}; "
        f"torch on {run['threads']} thread(s); 1-minute load average {run['load_start']:.1f} / {run['load_end']:.1f} "
        "at the start / end (a shared machine: seconds are upper bounds).  ",
        f"Data: simulated operator 0, {size['train_frames']} training frames; {size['held_out']} held-out operators x "
        f"{size['eval_frames']} frames, {size['pinch_frames']} pinch poses each; seed {run['seed']} "
        "(one training per hand); "
        f"perturbation directions seed 0, eps 5 mm, {size['n_dirs']} directions.",
        "",
        "GeoRT's recipe (`baselines/geort.py`): per-finger FK and IK MLPs of width 128, LeakyReLU + BatchNorm1d after "
        "both hidden layers; FK Adam 5e-4, batch 256, "
        f"{size['geort_fk_epochs']} epochs on {size['geort_fk_samples']} uniform joint samples (fitted once per hand); "
        f"IK AdamW 1e-4, batch {size['geort_batch']}, loss direction + 80 chamfer + 0.1 curvature + 1.0 pinch. "
        "Each row is one run scored at that IK step (constant learning rate: what a run of that length gives). "
        "Extent: mean over fingers of the mapped tips' largest per-axis range; coverage: 5 mm voxels of the uniform "
        "fingertip workspace within 1 cm of an end-to-end tip; pinch: robot thumb-finger < 1 cm on true pinch frames.",
        "",
    ]
    for hand in data["hands"]:
        v = hand["vector"]
        lines += [
            f"## {hand['hand']}",
            "",
            f"Robot fingertip extent {hand['robot_extent_mm']:.0f} mm; neural-FK held-out error "
            f"{', '.join(f'{e:.1f}' for e in hand['fk_error_mm'])} mm per finger ({hand['fk_steps']} FK steps, "
            f"{hand['fk_seconds']:.0f} s); {hand['seconds_per_ik_step']:.2f} s per IK step.",
            "",
            "| IK steps | e2e GMC | e2e LMC | mapper GMC | mapper LMC | extent mm | coverage % | pinch success % | "
            "pinch median mm | direction loss | training s |",
            "|---|---|---|---|---|---|---|---|---|---|---|",
        ]
        for r in hand["geort"]:
            lines.append(
                f"| {r['step']} | {r['e2e_gmc']:.1f} | {r['e2e_lmc']:.1f} | "
                f"{r['mapper_gmc']:.1f} | {r['mapper_lmc']:.1f} | "
                f"{r['mapped_extent_mm']:.0f} | {100 * r['coverage']:.1f} | {100 * r['pinch_success']:.0f} | "
                f"{r['pinch_median_mm']:.0f} | {r['losses']['direction']:.3f} | {r['train_seconds']:.0f} |"
            )
        lines += [
            f"| vector optimizer | {v['e2e_gmc']:.1f} | {v['e2e_lmc']:.1f} | | | | {100 * v['coverage']:.1f} | "
            f"{100 * v['pinch_success']:.0f} | {v['pinch_median_mm']:.0f} | | |",
            "",
        ]
    lines += [
        "## Why the earlier re-implementation collapsed",
        "",
        "It fed raw metre coordinates (a finger moves over ~0.1 m) into plain MLPs without GeoRT's BatchNorm1d layers, "
        "so every hidden unit saw a nearly constant input and the IK answered almost the same joints for every human "
        "point: its mapped extent was 0-1 mm on all seven hands with GMC 96-99 (docs/benchmarks.md at f0eff18). The "
        "direction term is a cosine and ignores the map's scale, and the squared Chamfer term of a collapsed cloud is "
        "a few 1e-3 m^2, too weak a pull at AdamW 1e-4. BatchNorm after each hidden layer rescales the centimetre "
        "input variation to unit variance in training, which is what lets GeoRT skip input normalisation; its running "
        "statistics take ~100 steps (momentum 0.1) to forget their initial unit variance, so very short runs still "
        "look shrunk in eval mode.",
        "",
        "GeoRT's paper on Allegro reports GMC 0.94 on its own MANUS data; the shape to reproduce is high GMC with the "
        "mapped extent and coverage of a map that fills the robot's space, and pinch gaps that close.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    import torch

    from lerobot_anydexrt.bench.report import machine
    from lerobot_anydexrt.provenance import code_fingerprint

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hands", nargs="+", default=["allegro"])
    parser.add_argument("--steps", type=int, default=1500, help="IK steps of the run (checkpoints below it scored)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-frames", type=int, default=FULL.eval_frames)
    parser.add_argument("--threads", type=int, default=1, help="torch threads per hand")
    parser.add_argument("--jobs", type=int, default=1, help="hands checked at once (one process each)")
    parser.add_argument("--out", type=Path, default=Path("docs"))
    parser.add_argument("--render-only", action="store_true", help="rewrite the page from its JSON")
    args = parser.parse_args(argv)
    page, blob = args.out / PAGE, (args.out / PAGE).with_suffix(".json")
    args.out.mkdir(parents=True, exist_ok=True)
    if not args.render_only:
        torch.set_num_threads(args.threads)
        size = replace(FULL, eval_frames=args.eval_frames)
        load_start = os.getloadavg()[0]
        hands = _check_hands(args.hands, args.steps, size, args.seed, args.jobs, args.threads)
        m = machine()
        run = {
            "command": "python -m lerobot_anydexrt.bench.geort_check "
            + " ".join(sys.argv[1:] if argv is None else argv),
            "date": datetime.datetime.now().isoformat(timespec="minutes"),
            "code_fingerprint": code_fingerprint(),
            "machine": f"{m['processor']}, {m['cpu_count']} logical CPUs",
            "threads": torch.get_num_threads(),
            "load_start": load_start,
            "load_end": os.getloadavg()[0],
            "seed": args.seed,
        }
        size_fields = ("train_frames", "held_out", "eval_frames", "pinch_frames", "n_dirs", "geort_batch")
        size_fields += ("geort_fk_epochs", "geort_fk_samples")
        data = {"run": run, "size": {k: getattr(size, k) for k in size_fields}, "hands": hands}
        blob.write_text(json.dumps(data, indent=1))
    page.write_text(render(json.loads(blob.read_text())))
    print(f"wrote {page}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
