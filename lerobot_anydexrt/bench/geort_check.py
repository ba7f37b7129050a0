"""Does the GeoRT re-implementation reproduce GeoRT's own claims? -> docs/bench-geort.md and its JSON.

GeoRT claims high global motion consistency with real coverage of the robot's fingertip space and
pinches that close. One GeoRT training per hand on the study's training set (`sizes.FULL` data), scored
at IK-step checkpoints with the benchmark's evaluation on the held-out operators; beside it the vector
optimizer (deterministic, one run) for coverage, and the robot's own fingertip extent. The page is
rendered from the JSON alone (`geort_page.render`), so `--render-only` rewrites it without training.

    python -m lerobot_anydexrt.bench.geort_check --hands allegro wuji --steps 1500
"""

from __future__ import annotations

import argparse
import json
import os
import time
from dataclasses import replace
from typing import Any

import numpy as np

from lerobot_anydexrt.bench import protocol
from lerobot_anydexrt.bench.geort_page import PAGE, render
from lerobot_anydexrt.bench.sizes import FULL, BenchSize

CHECKPOINTS = (250, 500, 1000, 1500, 2000, 3000, 5000)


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


def main(argv: list[str] | None = None) -> int:
    import torch

    from lerobot_anydexrt.bench.report import page_arguments, page_run, write_page

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--hands", nargs="+", default=["allegro"])
    parser.add_argument("--steps", type=int, default=1500, help="IK steps of the run (checkpoints below it scored)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--eval-frames", type=int, default=FULL.eval_frames)
    parser.add_argument("--threads", type=int, default=1, help="torch threads per hand")
    parser.add_argument("--jobs", type=int, default=1, help="hands checked at once (one process each)")
    page_arguments(parser)
    args = parser.parse_args(argv)
    data = None
    if not args.render_only:
        torch.set_num_threads(args.threads)
        size = replace(FULL, eval_frames=args.eval_frames)
        load_start = os.getloadavg()[0]
        hands = _check_hands(args.hands, args.steps, size, args.seed, args.jobs, args.threads)
        run = {**page_run("lerobot_anydexrt.bench.geort_check", argv, load_start), "seed": args.seed}
        size_fields = ("train_frames", "held_out", "eval_frames", "pinch_frames", "n_dirs", "geort_batch")
        size_fields += ("geort_fk_epochs", "geort_fk_samples")
        data = {"run": run, "size": {k: getattr(size, k) for k in size_fields}, "hands": hands}
    write_page(args.out, PAGE, render, data)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
