"""The AnyDexRT retargeter against issue 3's quality bar -> docs/retargeter.md and its JSON.

The benchmark's protocol (`bench.protocol`): AnyDexRT trains on simulated operator 0's training set
(recording, anchors, contact poses) and is scored by `bench.evaluate` on the held-out operators, each
size-matched to the training hand. Per hand:

- seed 0: mapper and end-to-end GMC / LMC, on-manifold directions (the held-out operators' own
  trajectory motion), the pinch snap off, mapped extent and anchor error, pinch success on the pinch set
  with and without the contact classifier (per pair and on the pairs the robot can close, with false
  alarms on the motion frames), solver variants and the optional damped IK (frame-to-frame LMC, joint
  jumps and thread time on the contiguous held-out trajectories), the size match off, and
  dex-retargeting's vector optimizer on the same frames;
- every seed: LMC and the mapped tips of fixed frames (their spread is `summary.spread_mm`);
- rotations about y of training and test data alike (`protocol.misalignment`).

Results are cached per (hand, seed, rotation) under a folder named by the code and size fingerprints, so an
interrupted run resumes. The page is rendered from the JSON alone (`retargeter_page.render`).

    python -m lerobot_anydexrt.bench.retargeter_study [--quick] [--hands wuji inspire] [--out docs]
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import time
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.bench import protocol
from lerobot_anydexrt.bench.cache import ResultCache, TaskKey
from lerobot_anydexrt.bench.evaluate import DIRECTION_SEED, evaluate
from lerobot_anydexrt.bench.methods import FitContext, Fitted, method, train_anydexrt
from lerobot_anydexrt.bench.retargeter_page import DEFAULT_SOLVER, PAGE, render
from lerobot_anydexrt.bench.runner import DEFAULT, rotation_variant
from lerobot_anydexrt.bench.sizes import FULL, QUICK, BenchSize

HANDS = ("wuji", "ability", "allegro", "inspire", "leap", "shadow", "xhand")
IK_ITERS = (1,)  # the solver's optional damped IK steps, measured against none (the default solver's row)
# The solver's search options against its default (a blend of the nearest samples, `SolverConfig.blend`).
SOLVER_VARIANTS = {
    DEFAULT_SOLVER: {},
    "nearest sample (blend 1, the paper's)": {"blend": 1},
    "blend 8": {"blend": 8},
    "continuity 1 mm, 8 candidates": {"blend": 1, "continuity_m": 1e-3, "candidates": 8},
    "human-like table alone (no reach samples)": {"reach_sampler": None},
}
METHOD = "anydexrt-study"
PINCH_GAP_M = 0.015  # a true thumb-finger gap below this is a pinch (the metric's own threshold)
FAR_GAP_M = 0.03


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


class Study:
    """The training set, the held-out operators (size-matched, unmatched, and their contiguous trajectories)."""

    def __init__(self, size: BenchSize, extras: dict[str, int], cache: Path) -> None:
        self.size, self.extras = size, extras
        self.cache = ResultCache(cache)
        log("recording the simulated operators")
        self.train = protocol.training_set(size.train_frames, size.contact_poses)
        self.unmatched = protocol.held_out_sets(size.held_out, size.eval_frames, size.pinch_frames)
        self.tests = protocol.size_matched(self.unmatched, self.train)
        self.trajectories = protocol.size_matched(
            protocol.held_out_sets(size.held_out, protocol.TRAJECTORY_FRAMES, 1), self.train
        )
        self.context = FitContext()
        self._hands: dict[str, Any] = {}

    def hand(self, name: str) -> Any:
        from lerobot_anydexrt.hands import load_hand

        if name not in self._hands:
            self._hands[name] = load_hand(name)
        return self._hands[name]

    def result(self, hand_name: str, seed: int, degrees: float) -> dict[str, Any]:
        """The cached figures of (hand, seed, rotation about y), trained and scored when missing."""
        key = TaskKey(hand_name, METHOD, rotation_variant("y", degrees) if degrees else DEFAULT, seed)
        cached = self.cache.get(key)
        if cached is not None:
            return cached
        rotation = protocol.misalignment("y", degrees)
        train, tests = self.train.rotated(rotation), [t.rotated(rotation) for t in self.tests]
        hand = self.hand(hand_name)
        start = time.perf_counter()
        r, info = train_anydexrt(hand, train, seed, self.size, self.context)
        out = self.scores(r, hand, train, tests)
        out["train_seconds"] = info["train_seconds"]
        if seed == 0 and not degrees:
            out |= self.seed0_figures(r, hand)
        self.cache.put(key, out)
        log(
            f"{hand_name} seed {seed} rot {degrees:+.0f}: mapper LMC {out['mapper']['lmc']:.1f}, end-to-end LMC "
            f"{out['e2e']['lmc']:.1f} ({time.perf_counter() - start:.0f} s)"
        )
        return out

    def scores(self, r: Any, hand: Any, train: protocol.TrainingSet, tests: list[protocol.TestSet]) -> dict[str, Any]:
        """The bench's evaluation, the mapped extent per finger, the anchor error and the probe's mapped tips."""
        from lerobot_anydexrt.hands.tables import sample_table
        from lerobot_anydexrt.retarget.robot_anchors import anchor_pairs

        scored = evaluate(_fitted(r), hand, tests, self.size, full=False)
        x = np.concatenate([t.motion.fingertips for t in tests])
        mapped = r.map_fingertips(x)
        h_anchor, r_anchor = anchor_pairs(hand, train.anchors)
        anchor_err = []
        for f, (h, a) in enumerate(zip(h_anchor, r_anchor)):
            probe = np.pad(h[:, None], ((0, 0), (f, 4 - f), (0, 0)))  # finger f's anchors, the others at the wrist
            anchor_err.append(float(np.linalg.norm(r.map_fingertips(probe)[:, f] - a, axis=-1).mean() * 1000))
        return {
            "mapper": _motion(scored["mapper"]),
            "e2e": _motion(scored["end_to_end"]),
            "mapped_extent_mm": (np.ptp(mapped, axis=0).max(-1) * 1000).tolist(),
            "robot_extent_mm": (np.ptp(sample_table(hand).tips, axis=0).max(-1) * 1000).tolist(),
            "anchor_error_mm": anchor_err,
            "probe_mapped": mapped[: self.extras["spread_points"]].tolist(),
        }

    def seed0_figures(self, r: Any, hand: Any) -> dict[str, Any]:
        """Everything the page reports for seed 0 only (unrotated)."""
        from lerobot_anydexrt.metrics import end_to_end, human_motion_directions, motion_consistency
        from lerobot_anydexrt.retarget.solver import SolverConfig

        x = np.concatenate([t.motion.fingertips for t in self.tests])
        frames = np.concatenate([t.motion.frames for t in self.tests])
        trajectory = np.concatenate([t.motion.fingertips for t in self.trajectories])
        episodes = np.concatenate([np.full(len(t.motion), k) for k, t in enumerate(self.trajectories)])
        dirs = human_motion_directions(x, trajectory, n_dirs=self.size.n_dirs, episodes=episodes)
        on_manifold = motion_consistency(end_to_end(r.step_batch, hand), x, frames, directions=dirs)
        pinch = self.pinch_figures(r, hand)
        r.use_contact = False
        no_snap = self.motion(r, hand, self.tests)
        r.use_contact = True
        fires = r.contact(x).max(-1) > 0.5
        known = {"lmc_no_snap": no_snap["e2e"]["lmc"], "pinch": pinch["with"]["success"]}
        solvers = {}
        for name, overrides in SOLVER_VARIANTS.items():
            r.use_solver(SolverConfig(**overrides))
            solvers[name] = self.solver_figures(r, hand, known if not overrides else None)
        r.use_solver(SolverConfig())
        unmatched = self.motion(r, hand, self.unmatched)
        peer = evaluate(method("optimization-vector").fit(hand, self.train, 0, self.size, self.context), hand,
                        self.tests, self.size, full=False)  # fmt: skip
        return {
            "on_manifold": {"gmc": on_manifold.gmc, "lmc": on_manifold.lmc},
            "pinch": pinch,
            "solvers": solvers,
            "without_size_match": {"mapper": unmatched["mapper"]["lmc"], "e2e": unmatched["e2e"]["lmc"]},
            "ik": self.ik_figures(r, hand, solvers[DEFAULT_SOLVER]),
            "e2e_no_snap": {**no_snap["e2e"], "firing": float(fires.mean())},
            "peer": _motion(peer["end_to_end"]) | {"n": len(x)},
        }

    def motion(self, r: Any, hand: Any, tests: list[protocol.TestSet]) -> dict[str, Any]:
        scored = evaluate(_fitted(r), hand, tests, self.size, full=False)
        return {"mapper": _motion(scored["mapper"]), "e2e": _motion(scored["end_to_end"])}

    def solver_figures(self, r: Any, hand: Any, known: dict[str, Any] | None) -> dict[str, Any]:
        """End-to-end LMC with and without the snap, zero responses and pinch success (`known`: the figures
        the default solver already has), the solved tips' distance to the mapped targets and, on the contiguous
        trajectories (stateful `retarget`), frame-to-frame LMC, joint jumps and thread time per frame."""
        from lerobot_anydexrt.metrics import end_to_end, frame_to_frame_consistency

        known = dict(known or {})
        e2e = self.motion(r, hand, self.tests)["e2e"]
        known |= {"lmc": e2e["lmc"], "zero": e2e["zero_response"]}
        if "pinch" not in known:
            known["pinch"] = self.pinch_figures(r, hand)["with"]["success"]
            r.use_contact = False
            known["lmc_no_snap"] = self.motion(r, hand, self.tests)["e2e"]["lmc"]
            r.use_contact = True
        n = self.extras["f2f_frames"]
        tips = np.concatenate([t.motion.fingertips[:n] for t in self.trajectories])
        frames = np.concatenate([t.motion.frames[:n] for t in self.trajectories])
        episodes = np.concatenate([np.full(min(n, len(t.motion)), k) for k, t in enumerate(self.trajectories)])
        f2f = frame_to_frame_consistency(end_to_end(r.step_batch, hand), tips, frames, episodes=episodes)
        jumps, times = self.stateful(r, [t.motion.fingertips[:n] for t in self.trajectories])
        return {
            **known,
            "target_error_mm": self.target_error_mm(r, hand),
            "f2f_lmc": f2f.lmc,
            "f2f_zero": float(f2f.zero_response.mean()),
            "latency_us": float(np.median(times) / 1e3),
            "jump_median_rad": float(np.median(jumps)),
            "jump_p99_rad": float(np.percentile(jumps, 99)),
        }

    def target_error_mm(self, r: Any, hand: Any) -> float:
        """Median distance of the solved fingertip (snap off) to its mapped target on the motion frames."""
        x = np.concatenate([t.motion.fingertips for t in self.tests])
        r.use_contact = False
        try:
            return float(np.median(np.linalg.norm(hand.fingertips(r.retarget_batch(x)) - r.map_fingertips(x), axis=-1))
                         * 1000)  # fmt: skip
        finally:
            r.use_contact = True

    @staticmethod
    def stateful(r: Any, pieces: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """Joint jumps between consecutive frames and the thread time of each stateful `retarget` call."""
        jumps, times = [], []
        for piece in pieces:
            r.reset()
            q = []
            for frame in piece:
                start = time.thread_time_ns()
                q.append(r.retarget(frame))
                times.append(time.thread_time_ns() - start)
            jumps.append(np.abs(np.diff(np.stack(q), axis=0)).max(-1))
        return np.concatenate(jumps), np.asarray(times)

    def ik_figures(self, r: Any, hand: Any, default: dict[str, Any]) -> dict[str, Any]:
        """The solver's optional damped IK on top of its answer against none (`default`, the default solver's)."""
        from lerobot_anydexrt.retarget.solver import SolverConfig

        keys = ("lmc", "zero", "lmc_no_snap", "target_error_mm", "latency_us")
        out = {"0": {k: default[k] for k in keys}}
        frames = self.trajectories[0].motion.fingertips[: self.extras["ik_latency_frames"]]
        for iters in IK_ITERS:
            r.use_solver(SolverConfig(ik_iters=iters))
            snap = self.motion(r, hand, self.tests)["e2e"]
            r.use_contact = False
            no_snap = self.motion(r, hand, self.tests)["e2e"]
            r.use_contact = True
            _, times = self.stateful(r, [frames])
            out[str(iters)] = {
                "lmc": snap["lmc"],
                "zero": snap["zero_response"],
                "lmc_no_snap": no_snap["lmc"],
                "target_error_mm": self.target_error_mm(r, hand),
                "latency_us": float(np.median(times) / 1e3),
            }
        r.use_solver(SolverConfig())
        return out

    def pinch_figures(self, r: Any, hand: Any) -> dict[str, Any]:
        """Pinch success on the pinch set's true pinch frames, snap on and off, per pair and over the pairs the
        robot can close at all (its pinch templates reach the success distance), and the classifier's false
        alarms on the motion frames (no pair within 1.5 cm / every pair beyond 3 cm)."""
        from lerobot_anydexrt.metrics import pinch_metrics
        from lerobot_anydexrt.metrics.pinch import ROBOT_SUCCESS_M

        truth = np.concatenate([t.pinch_true for t in self.tests])
        measured = np.concatenate([t.pinch for t in self.tests])
        gap = np.linalg.norm(truth[:, 1 : r.n_fingers] - truth[:, :1], axis=-1)
        reachable = np.array(
            [
                len(p.tips) > 0 and np.linalg.norm(p.tips[:, :3] - p.tips[:, 3:], axis=-1).min() < ROBOT_SUCCESS_M
                for p in r.templates.pairs
            ]
        )
        pinch: dict[str, Any] = {"reachable_pairs": reachable.tolist()}
        for use in (True, False):
            r.use_contact = use
            res = pinch_metrics(truth, hand.fingertips(r.retarget_batch(measured)))
            weights = np.where(reachable, res.n_pinch, 0)
            pinch["with" if use else "without"] = {
                "success": res.overall_success_rate,
                "median_mm": res.overall_median_distance * 1000,
                "n": res.n_total,
                "per_pair": np.nan_to_num(res.success_rate).tolist(),
                "n_pair": res.n_pinch.tolist(),
                "reachable_success": float((np.nan_to_num(res.success_rate) * weights).sum() / max(weights.sum(), 1)),
            }
        r.use_contact = True
        glove_gap = np.linalg.norm(measured[:, 1 : r.n_fingers] - measured[:, :1], axis=-1)[gap < PINCH_GAP_M]
        pinch["glove_gap_median_mm"] = float(np.median(glove_gap) * 1000) if glove_gap.size else float("nan")
        motion = [t.motion for t in self.tests]
        true_motion = np.concatenate([m.true_fingertips for m in motion])
        motion_gap = np.linalg.norm(true_motion[:, 1 : r.n_fingers] - true_motion[:, :1], axis=-1)
        fires = r.contact(np.concatenate([m.fingertips for m in motion])).max(-1) > 0.5
        pinch["false_alarm"] = _share(fires[(motion_gap >= PINCH_GAP_M).all(-1)])
        pinch["false_alarm_far"] = _share(fires[(motion_gap > FAR_GAP_M).all(-1)])
        return pinch


def _share(flags: np.ndarray) -> float:
    return float(flags.mean()) if flags.size else float("nan")


def _fitted(r: Any) -> Fitted:
    """A runtime `Retargeter` behind the bench's `Fitted` interface (its current solver and snap settings)."""
    return Fitted(r.step_batch, r.retarget, r.reset, r.map_fingertips)


def _motion(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: summary[k] for k in ("gmc", "lmc", "zero_response", "per_finger_lmc")}


def jobs(hands: list[str], seeds: int, rotations: list[float]) -> list[tuple[str, int, float]]:
    """Most informative first, so an interrupted (and resumed) run reports every hand on every bar early:
    seed 0; the largest rotations; seeds 1-2; the other rotations; the other seeds."""
    rounds = [
        [("rot", d) for d in rotations if abs(d) >= 90],
        [("seed", s) for s in range(1, min(3, seeds))],
        [("rot", d) for d in rotations if abs(d) < 90],
        [("seed", s) for s in range(3, seeds)],
    ]
    out = [(h, 0, 0.0) for h in hands]
    for items in rounds:
        out += [(h, 0, float(v)) if kind == "rot" else (h, int(v), 0.0) for kind, v in items for h in hands]
    return out


def hand_rules(hand: Any) -> dict[str, list[str]]:
    """Fingers whose robot anchors are bending only, and fingers whose human-like abduction is narrower than
    the URDF's (`hands/samplers.human_like_limits`)."""
    from lerobot_anydexrt.hands.samplers import human_like_limits
    from lerobot_anydexrt.retarget.robot_anchors import LATERAL, anchor_kinds

    lower, upper = human_like_limits(hand)
    return {
        "bending_only": [f for f in hand.fingers if LATERAL not in anchor_kinds(hand, f)],
        "abduction_limited": [
            f
            for f in hand.fingers
            if any(lower[j] > hand.lower[j] or upper[j] < hand.upper[j] for j in hand.roles[f].abduction)
        ],
    }


def _training_settings(size: BenchSize) -> dict[str, Any]:
    from lerobot_anydexrt.retarget.training import TrainConfig

    base = TrainConfig()
    config = TrainConfig(points_per_epoch=-(-size.anydexrt_steps // base.epochs) * base.batch_size)
    c = config.constants
    return {
        "steps": config.total_steps,
        "table": config.robot_table_size,
        "hand_scales": list(config.hand_scales),
        "input_jitter": c.input_jitter,
        "contact_steps_per_step": c.contact_steps_per_step,
        "contact_batch": c.contact_batch,
        "contact_shift_mm": 1000 * c.contact_shift_m,
        "contact_scale_pct": 100 * c.contact_scale,
        "contact_average": c.contact_average,
        "contact_decay": config.contact_decay,
    }


def main(argv: list[str] | None = None) -> int:
    import torch

    from lerobot_anydexrt.bench.report import page_arguments, page_run, versions, write_page
    from lerobot_anydexrt.frames import FRAME_RULE_VERSION
    from lerobot_anydexrt.provenance import code_fingerprint
    from lerobot_anydexrt.settings import cache_dir

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="two hands at the bench's quick size (minutes)")
    parser.add_argument("--hands", nargs="+", choices=HANDS, default=None)
    parser.add_argument("--seeds", type=int, default=None, help="training seeds (default: the size's)")
    parser.add_argument("--rotations", type=float, nargs="*", default=None, help="degrees about y")
    parser.add_argument("--train-frames", type=int, default=None)
    parser.add_argument("--contact-poses", type=int, default=None, help="labelled contact poses of the training set")
    parser.add_argument("--held-out", type=int, default=None, help="held-out operators")
    parser.add_argument("--eval-frames", type=int, default=None, help="scored frames per held-out operator")
    parser.add_argument("--pinch-frames", type=int, default=None, help="pinch-set poses per held-out operator")
    parser.add_argument("--steps", type=int, default=None, help="AnyDexRT training steps")
    parser.add_argument("--f2f-frames", type=int, default=1000, help="trajectory frames per operator, stateful")
    parser.add_argument("--ik-latency-frames", type=int, default=100, help="frames timed for the optional IK")
    parser.add_argument("--spread-points", type=int, default=200, help="frames whose mapped tips spread over seeds")
    parser.add_argument("--cache", type=Path, default=None)
    page_arguments(parser)
    args = parser.parse_args(argv)
    data = None
    if not args.render_only:
        torch.set_num_threads(1)
        base = QUICK if args.quick else FULL
        hands = args.hands or (["wuji", "inspire"] if args.quick else list(HANDS))
        overrides = {
            "seeds": args.seeds,
            "rotations": None if args.rotations is None else tuple(args.rotations),
            "train_frames": args.train_frames,
            "contact_poses": args.contact_poses,
            "held_out": args.held_out,
            "eval_frames": args.eval_frames,
            "pinch_frames": args.pinch_frames,
            "anydexrt_steps": args.steps,
        }
        size = replace(base, **{k: v for k, v in overrides.items() if v is not None})
        extras = {k: getattr(args, k) for k in ("f2f_frames", "ik_latency_frames", "spread_points")}
        tag = hashlib.sha256(json.dumps([size.fingerprint(), extras]).encode()).hexdigest()[:10]
        cache = args.cache or cache_dir() / "retargeter_study" / f"{code_fingerprint()}-{tag}"
        started, load_start = time.time(), os.getloadavg()[0]
        study = Study(size, extras, cache)
        results = []
        for hand, seed, degrees in jobs(hands, size.seeds, list(size.rotations)):
            results.append({"hand": hand, "seed": seed, "rotation": degrees, **study.result(hand, seed, degrees)})
        run = {
            **page_run("lerobot_anydexrt.bench.retargeter_study", argv, load_start),
            "frame_rule": FRAME_RULE_VERSION,
            "versions": versions(),
            "minutes": (time.time() - started) / 60,
            "direction_seed": DIRECTION_SEED,
            "cache": str(cache),
        }
        data = {
            "run": run,
            "size": asdict(size),
            "extras": extras,
            "training": _training_settings(size),
            "operators": [{"operator": t.name, "size_factor": t.size_factor} for t in study.tests],
            "hands": hands,
            "rules": {h: hand_rules(study.hand(h)) for h in hands},
            "results": results,
        }
    write_page(args.out, PAGE, render, data)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
