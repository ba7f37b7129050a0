"""Issue 3's quality bar for the AnyDexRT retargeter on the seven hands, with held-out simulated operators.

Protocol: train on simulated operator 0 (a glove recording of free motion and held pinches, and its own
anchors measured through the same glove); test on operators 1 and 2 (other hands, other gloves), never
seen in training. Every figure at both levels of `notes/evaluation.md` - mapper level (the mapped targets
with the frame of their nearest robot sample) and end to end (FK of the solved joints) - with the mapped
extent and the anchor error beside them, since a collapsed map scores well on mapper LMC alone.

Per hand:
- seed 0: GMC / LMC mapper and end to end (eps 5 mm, 4 random directions), end to end with on-manifold
  directions (the test operators' own frame-to-frame motion near each sample, `human_motion_directions`),
  frame-to-frame LMC on the test trajectory, mapped extent and anchor error, pinch success on frames
  where the *true* thumb-finger gap is < 1.5 cm (the glove reads those fingertips apart: its pinch gap)
  with the classifier's snapping on and off, the solver's default blend against the nearest sample alone,
  a wider blend and the continuity option (end-to-end LMC, target error, pinch success, frame-to-frame
  LMC, joint jumps between frames, time per frame), and the solver's optional damped IK step against
  none (end-to-end LMC, target error, latency);
- seeds 0-4: std of LMC and the mapped-tip spread (std of the mapped position of fixed test points across
  seeds, mean over points and fingers);
- rotations about y by -90, -45, 45, 90 degrees of training and test data (and anchors) alike: LMC change;
- dex-retargeting's vector optimizer (offline protocol) end to end on the same test frames (by default
  all --n of them; ~30 s per hand), beside AnyDexRT on those frames.

Resumable: each trained artifact and each result is cached under --cache (default
$ANYDEXRT_CACHE_DIR/bench_retargeter/<code fingerprint>: a change to the package code that computes
results starts a fresh cache, `provenance.code_fingerprint`); a result is also recomputed when the
solver settings or the frame rule change, an artifact when its solver table no longer matches.

    python benchmarks/bench_retargeter.py [--quick] [--hands wuji inspire] [--seeds 5] [--out docs/retargeter.md]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import torch  # noqa: E402

from lerobot_anydexrt.bench.summary import spread_mm as seed_spread_mm  # noqa: E402
from lerobot_anydexrt.frames import FRAME_RULE_VERSION  # noqa: E402
from lerobot_anydexrt.provenance import code_fingerprint  # noqa: E402
from lerobot_anydexrt.settings import cache_dir  # noqa: E402

HANDS = ("wuji", "ability", "allegro", "inspire", "leap", "shadow", "xhand")
ROTATIONS = (-90.0, -45.0, 45.0, 90.0)
IK_ITERS = (1,)  # the solver's optional damped IK steps, measured against none (the default solver's row)
# The solver's search options against its default (a blend of the nearest samples, `SolverConfig.blend`).
DEFAULT_SOLVER = "blend (default)"
SOLVER_VARIANTS = {
    DEFAULT_SOLVER: {},
    "nearest sample (blend 1, the paper's)": {"blend": 1},
    "blend 8": {"blend": 8},
    "continuity 1 mm, 8 candidates": {"blend": 1, "continuity_m": 1e-3, "candidates": 8},
}
TRAIN_OPERATOR, TEST_OPERATORS = 0, (1, 2)


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


# --- data -------------------------------------------------------------------------------------------
def operator_data(index: int, n: int, seed: int, with_anchors: bool):
    """A glove recording (measured HumanData, true tips inside) of operator `index`, and its anchors."""
    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.glove import SimulatedGlove
    from lerobot_anydexrt.human.operator import SimulatedOperator
    from lerobot_anydexrt.human.recording import record

    op = SimulatedOperator.create(index)
    human = record(op, n, seed=seed).measured
    if not with_anchors:
        return human, None
    glove = SimulatedGlove(op, seed=seed)
    return human, human_anchors(op, np.random.default_rng([seed, op.index, op.population_seed, 1]), glove.keypoints)


def rotated(human, anchors, degrees: float):
    from scipy.spatial.transform import Rotation

    from lerobot_anydexrt.human.data import rotate_y

    if not degrees:
        return human, anchors
    return rotate_y(human, degrees), None if anchors is None else anchors.rotated(
        Rotation.from_euler("y", degrees, degrees=True)
    )


# --- one trained retargeter -------------------------------------------------------------------------
class Bench:
    def __init__(self, args: argparse.Namespace):
        from lerobot_anydexrt.human.data import concat, scaled
        from lerobot_anydexrt.human.hand_size import operator_palm_length

        self.args = args
        self.root = Path(args.cache)
        (self.root / "results").mkdir(parents=True, exist_ok=True)
        log("recording the simulated operators")
        self.train_human, self.train_anchors = operator_data(TRAIN_OPERATOR, args.train_frames, 0, True)
        tests = [operator_data(k, args.test_frames, k, False)[0] for k in TEST_OPERATORS]
        for k in range(1, len(tests)):  # one timeline: each recording starts after the previous one
            tests[k] = dataclasses.replace(tests[k], timestamps=tests[k].timestamps + tests[k - 1].timestamps[-1] + 1.0)
        # The retargeter's size match (`Retargeter.set_operator`), applied to each test operator's data:
        # every method sees the same frames, each operator's hand scaled to the training hand's palm.
        palm = operator_palm_length(self.train_human.keypoints)
        self.size_factors = [palm / operator_palm_length(t.keypoints) for t in tests]
        self.test_human_unmatched = concat(tests)
        self.test_human = concat([scaled(t, f) for t, f in zip(tests, self.size_factors)])
        # Trajectory pieces of each test operator for the frame-to-frame figures.
        self.episodes = np.concatenate([np.full(len(t), k) for k, t in enumerate(tests)])
        rng = np.random.default_rng(0)
        self.pick = np.sort(rng.choice(len(self.test_human), size=min(args.n, len(self.test_human)), replace=False))
        self.peer_pick = self.pick[:: max(1, len(self.pick) // args.peer_n)][: args.peer_n]
        self._templates: dict[str, object] = {}
        self._hands: dict[str, object] = {}

    def hand(self, name: str):
        from lerobot_anydexrt.hands import load_hand

        if name not in self._hands:
            self._hands[name] = load_hand(name)
        return self._hands[name]

    def config(self, seed: int):
        from lerobot_anydexrt.retarget.training import TrainConfig

        extra = {"points_per_epoch": self.args.steps // 20 * 2048} if self.args.steps else {}
        return TrainConfig(seed=seed, progress=False, robot_table_size=self.args.table, **extra)

    def retargeter(self, hand_name: str, seed: int, degrees: float):
        """The cached artifact of (hand, seed, rotation), trained on operator 0 when missing."""
        from lerobot_anydexrt.errors import ArtifactError
        from lerobot_anydexrt.retarget import Retargeter
        from lerobot_anydexrt.retarget.training import train

        hand = self.hand(hand_name)
        path = self.root / "artifacts" / f"{hand_name}_s{seed}_r{degrees:+.0f}"
        try:
            return Retargeter.load(path, hand)
        except ArtifactError:
            pass
        human, anchors = rotated(self.train_human, self.train_anchors, degrees)
        start = time.perf_counter()
        trained = train(hand, human, anchors, self.config(seed))
        r = Retargeter.from_trained(trained, hand, templates=self._templates.get(hand_name))
        self._templates[hand_name] = r.templates
        r.save(path)
        log(f"trained {hand_name} seed {seed} rot {degrees:+.0f} in {time.perf_counter() - start:.0f} s")
        return r

    # --- one evaluation -----------------------------------------------------------------------------
    def result(self, hand_name: str, seed: int, degrees: float) -> dict:
        from lerobot_anydexrt.retarget.solver import SolverConfig

        path = self.root / "results" / f"{hand_name}_s{seed}_r{degrees:+.0f}.json"
        key = {"solver": SolverConfig().to_dict(), "n": len(self.pick), "frame_rule": FRAME_RULE_VERSION}
        if path.is_file():
            cached = json.loads(path.read_text())
            if all(cached.get(k) == v for k, v in key.items()):
                return cached
        r = self.retargeter(hand_name, seed, degrees)
        if r.solver.config != SolverConfig():  # an artifact cached before the solver defaults changed
            r.use_solver(SolverConfig())
        out = {**key, **self.evaluate(r, degrees, full=seed == 0 and not degrees)}
        path.write_text(json.dumps(out))
        log(
            f"{hand_name} seed {seed} rot {degrees:+.0f}: mapper LMC {out['mapper']['lmc']:.1f}, end-to-end LMC "
            f"{out['e2e']['lmc']:.1f}"
        )
        return out

    def evaluate(self, r, degrees: float, full: bool) -> dict:
        from lerobot_anydexrt.hands.tables import sample_table
        from lerobot_anydexrt.metrics import end_to_end, mapper_level, motion_consistency
        from lerobot_anydexrt.retarget.robot_anchors import anchor_pairs

        human, anchors = rotated(self.test_human, None, degrees)
        x, frames = human.fingertips[self.pick], human.frames[self.pick]
        table = sample_table(r.hand, sampler=r.table.sampler, n=r.table.n, seed=r.table.seed)
        mapper = motion_consistency(mapper_level(r.map_fingertips, table.tips, table.frames), x, frames)
        e2e = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames)
        mapped = r.map_fingertips(x)
        _, train_anchors = rotated(self.train_human, self.train_anchors, degrees)
        h_anchor, r_anchor = anchor_pairs(r.hand, train_anchors)
        anchor_err = [
            float(
                np.linalg.norm(
                    r.map_fingertips(np.pad(h[:, None], ((0, 0), (f, 4 - f), (0, 0))))[:, f] - a, axis=-1
                ).mean()
                * 1000
            )
            for f, (h, a) in enumerate(zip(h_anchor, r_anchor))
        ]
        out = {
            "mapper": {"gmc": mapper.gmc, "lmc": mapper.lmc, "per_finger_lmc": mapper.per_finger_lmc.tolist()},
            "e2e": {
                "gmc": e2e.gmc,
                "lmc": e2e.lmc,
                "per_finger_lmc": e2e.per_finger_lmc.tolist(),
                "zero": e2e.zero_response.tolist(),
            },
            "mapped_extent_mm": (np.ptp(mapped, axis=0).max(-1) * 1000).tolist(),
            "robot_extent_mm": (np.ptp(table.tips, axis=0).max(-1) * 1000).tolist(),
            "anchor_error_mm": anchor_err,
            "probe_mapped": mapped[: self.args.spread_points].tolist(),
        }
        if full:
            out |= self.full_figures(r, human, x, frames, e2e)
        return out

    def full_figures(self, r, human, x, frames, e2e) -> dict:
        from lerobot_anydexrt.hands.tables import sample_table
        from lerobot_anydexrt.metrics import end_to_end, human_motion_directions, mapper_level, motion_consistency
        from lerobot_anydexrt.retarget.solver import SolverConfig

        dirs = human_motion_directions(x, human.fingertips, episodes=self.episodes)
        on_manifold = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames, directions=dirs)
        pinch = self.pinch_figures(r, human)
        fires = r.contact(human.fingertips).max(-1) > 0.5
        r.use_contact = False
        no_snap = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames)
        r.use_contact = True
        raw = self.test_human_unmatched
        table = sample_table(r.hand, sampler=r.table.sampler, n=r.table.n, seed=r.table.seed)
        unmatched = {
            "mapper": motion_consistency(
                mapper_level(r.map_fingertips, table.tips, table.frames),
                raw.fingertips[self.pick],
                raw.frames[self.pick],
            ).lmc,
            "e2e": motion_consistency(
                end_to_end(r.retarget_batch, r.hand), raw.fingertips[self.pick], raw.frames[self.pick]
            ).lmc,
        }
        known = {
            "lmc": e2e.lmc,
            "zero": float(e2e.zero_response.mean()),
            "lmc_no_snap": no_snap.lmc,
            "pinch": pinch["with"]["success"],
        }
        solvers = {}
        for name, overrides in SOLVER_VARIANTS.items():
            r.use_solver(SolverConfig(**overrides))
            solvers[name] = self.solver_figures(r, human, x, frames, known if not overrides else None)
        r.use_solver(SolverConfig())
        return {
            "on_manifold": {"gmc": on_manifold.gmc, "lmc": on_manifold.lmc},
            "pinch": pinch,
            "solvers": solvers,
            "without_size_match": unmatched,
            "ik": self.ik_figures(r, human, x, frames, solvers[DEFAULT_SOLVER]),
            "e2e_no_snap": {"gmc": no_snap.gmc, "lmc": no_snap.lmc, "firing": float(fires[self.pick].mean())},
            "peer_ours": self.peer_figures(lambda q, q0=None: r.retarget_batch(q, q0), r.hand),
            "peer_ours_no_snap": self.peer_no_snap(r),
        }

    def solver_figures(self, r, human, x, frames, known: dict | None = None) -> dict:
        """End-to-end LMC with and without the snap, zero responses and pinch success (`known`: those of the
        seed-0 evaluation, for the default solver), the distance of the solved tips to the mapped targets and,
        on the test trajectory (stateful `retarget`), frame-to-frame LMC, joint jumps and time per frame."""
        from lerobot_anydexrt.metrics import end_to_end, frame_to_frame_consistency, motion_consistency

        rows = slice(0, self.args.f2f_frames)
        if known is None:
            pert = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames)
            known = {
                "lmc": pert.lmc,
                "zero": float(pert.zero_response.mean()),
                "pinch": self.pinch_figures(r, human)["with"]["success"],
            }
            r.use_contact = False
            known["lmc_no_snap"] = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames).lmc
            r.use_contact = True
        f2f = frame_to_frame_consistency(
            end_to_end(r.retarget_batch, r.hand), human.fingertips[rows], human.frames[rows]
        )
        r.use_contact = False
        error = np.linalg.norm(r.hand.fingertips(r.retarget_batch(x)) - r.map_fingertips(x), axis=-1)
        r.use_contact = True
        r.reset()
        q, times = [], []
        for frame in human.fingertips[rows]:
            start = time.thread_time_ns()
            q.append(r.retarget(frame))
            times.append(time.thread_time_ns() - start)
        jump = np.abs(np.diff(np.stack(q), axis=0)).max(-1)
        return {
            **known,
            "target_error_mm": float(np.median(error) * 1000),
            "f2f_lmc": f2f.lmc,
            "f2f_zero": float(f2f.zero_response.mean()),
            "latency_us": float(np.median(times) / 1e3),
            "jump_median_rad": float(np.median(jump)),
            "jump_p99_rad": float(np.percentile(jump, 99)),
        }

    def ik_figures(self, r, human, x, frames, default: dict) -> dict:
        """The solver's optional damped IK on top of its answer (off by default) against none (`default`, the
        default solver's figures): end-to-end LMC with and without the snap, zero responses, distance of the
        solved tips to the mapped targets, latency."""
        from lerobot_anydexrt.metrics import end_to_end, motion_consistency
        from lerobot_anydexrt.retarget.solver import SolverConfig

        keys = ("lmc", "zero", "lmc_no_snap", "target_error_mm", "latency_us")
        out = {"0": {k: default[k] for k in keys}}
        for iters in IK_ITERS:
            r.use_solver(SolverConfig(ik_iters=iters))
            snap = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames)
            r.use_contact = False
            no_snap = motion_consistency(end_to_end(r.retarget_batch, r.hand), x, frames)
            error = np.linalg.norm(r.hand.fingertips(r.retarget_batch(x)) - r.map_fingertips(x), axis=-1)
            r.use_contact = True
            r.reset()
            times = []
            for frame in human.fingertips[: self.args.ik_latency_frames]:
                start = time.thread_time_ns()
                r.retarget(frame)
                times.append(time.thread_time_ns() - start)
            out[str(iters)] = {
                "lmc": snap.lmc,
                "zero": float(snap.zero_response.mean()),
                "lmc_no_snap": no_snap.lmc,
                "target_error_mm": float(np.median(error) * 1000),
                "latency_us": float(np.median(times) / 1e3),
            }
        r.use_solver(SolverConfig())
        return out

    @staticmethod
    def pinch_figures(r, human) -> dict:
        """Pinch success on frames whose *true* thumb-finger gap is < 1.5 cm, snap on and off, per pair, and
        over the pairs the robot can close at all (its pinch templates reach < 1 cm), with false alarms."""
        from lerobot_anydexrt.metrics import pinch_metrics
        from lerobot_anydexrt.metrics.pinch import ROBOT_SUCCESS_M

        truth, measured = human.true_fingertips, human.fingertips
        gap = np.linalg.norm(truth[:, 1 : r.n_fingers] - truth[:, :1], axis=-1)
        pinching = np.flatnonzero((gap < 0.015).any(-1))
        reachable = np.array(
            [
                len(p.tips) > 0 and np.linalg.norm(p.tips[:, :3] - p.tips[:, 3:], axis=-1).min() < ROBOT_SUCCESS_M
                for p in r.templates.pairs
            ]
        )
        pinch = {"reachable_pairs": reachable.tolist()}
        for use in (True, False):
            r.use_contact = use
            res = pinch_metrics(truth[pinching], r.hand.fingertips(r.retarget_batch(measured[pinching])))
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
        glove_gap = np.linalg.norm(measured[pinching, 1 : r.n_fingers] - measured[pinching, :1], axis=-1)[
            gap[pinching] < 0.015
        ]
        pinch["glove_gap_median_mm"] = float(np.median(glove_gap) * 1000)
        fires = r.contact(measured).max(-1) > 0.5
        pinch["false_alarm"] = float(fires[(gap >= 0.015).all(-1)].mean())  # no pair within 1.5 cm
        pinch["false_alarm_far"] = float(fires[(gap > 0.03).all(-1)].mean())  # every pair beyond 3 cm
        return pinch

    def peer_no_snap(self, r) -> dict:
        """AnyDexRT on the dex-retargeting frames with the pinch snap off (the peer has no such step)."""
        r.use_contact = False
        try:
            return self.peer_figures(lambda q, q0=None: r.retarget_batch(q, q0), r.hand)
        finally:
            r.use_contact = True

    def peer_figures(self, retarget, hand) -> dict:
        from lerobot_anydexrt.metrics import end_to_end, motion_consistency

        x, frames = self.test_human.fingertips[self.peer_pick], self.test_human.frames[self.peer_pick]
        res = motion_consistency(end_to_end(retarget, hand), x, frames)
        return {"gmc": res.gmc, "lmc": res.lmc, "n": len(x)}

    def peer(self, hand_name: str) -> dict:
        from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter

        path = self.root / "results" / f"{hand_name}_dexretargeting.json"
        key = {"n": len(self.peer_pick), "frame_rule": FRAME_RULE_VERSION}
        if path.is_file() and all(json.loads(path.read_text()).get(k) == v for k, v in key.items()):
            return json.loads(path.read_text())
        start = time.perf_counter()
        out = {**self.peer_figures(OptimizationRetargeter(self.hand(hand_name), "vector"), self.hand(hand_name)), **key}
        path.write_text(json.dumps(out))
        log(f"{hand_name} dex-retargeting: LMC {out['lmc']:.1f} ({time.perf_counter() - start:.0f} s)")
        return out


# --- report -----------------------------------------------------------------------------------------
def computed_span(root: Path) -> str:
    """When the cached results were computed (their files' times): a resumed run reports the whole span."""
    times = sorted(p.stat().st_mtime for p in (root / "results").glob("*.json"))
    if not times:
        return "no results"
    first, last = (datetime.datetime.fromtimestamp(t).strftime("%H:%M") for t in (times[0], times[-1]))
    return f"{len(times)} results computed {first}-{last} (cache file times)"


def git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
            cwd=Path(__file__).parent,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def f1(v) -> str:
    return "–" if v is None or (isinstance(v, float) and not np.isfinite(v)) else f"{v:.1f}"


def spread_mm(runs: list[dict]) -> float:
    """Mapped-tip spread over seeds (`bench.summary.spread_mm`: sample std, the benchmarks' one definition)."""
    return seed_spread_mm(np.array([x["probe_mapped"] for x in runs]))  # (S, P, F, 3)


def verdicts(results: dict, peers: dict, args: argparse.Namespace) -> list[str]:
    """One line per bar of issue 3: which hands meet it, from the figures above (only what was run)."""
    base = {h: results[(h, 0, 0.0)] for h in args.hands if (h, 0, 0.0) in results}

    def line(name: str, passed: dict[str, bool]) -> str:
        if not passed:
            return f"- {name}: not measured in this run."
        ok = [h for h, v in passed.items() if v]
        return f"- {name}: met on {len(ok)} of {len(passed)} hands measured ({', '.join(ok) or 'none'})."

    def rot(level: str) -> dict[str, bool]:
        return {
            h: all(abs(results[(h, 0, d)][level]["lmc"] - r[level]["lmc"]) <= 2 for d in args.rotations)
            for h, r in base.items()
            if all((h, 0, d) in results for d in args.rotations)
        }

    # A spread over seeds needs at least two of them: with one, both seed bars are "not measured".
    seeds = (
        {h: [results[(h, s, 0.0)] for s in range(args.seeds) if (h, s, 0.0) in results] for h in base}
        if args.seeds > 1
        else {}
    )

    def stable(level: str) -> dict[str, bool]:
        return {
            h: float(np.std([x[level]["lmc"] for x in runs], ddof=1)) <= 0.5
            for h, runs in seeds.items()
            if len(runs) == args.seeds
        }

    return [
        "Bars (seed 0 unless stated):",
        "",
        line("mapper-level LMC ≥ 90", {h: r["mapper"]["lmc"] >= 90 for h, r in base.items()}),
        line(
            "end-to-end LMC above dex-retargeting's on the same frames",
            {h: r["peer_ours"]["lmc"] > peers[h]["lmc"] for h, r in base.items() if h in peers and "peer_ours" in r},
        ),
        line(
            "the same with the pinch snap off (dex-retargeting has no such step)",
            {
                h: r["peer_ours_no_snap"]["lmc"] > peers[h]["lmc"]
                for h, r in base.items()
                if h in peers and "peer_ours_no_snap" in r
            },
        ),
        line(f"end-to-end LMC std ≤ 0.5 over {args.seeds} seeds", stable("e2e")),
        line(f"mapper-level LMC std ≤ 0.5 over {args.seeds} seeds", stable("mapper")),
        line(
            f"mapped-tip spread ≤ 2 mm over {args.seeds} seeds",
            {h: spread_mm(runs) <= 2 for h, runs in seeds.items() if len(runs) == args.seeds},
        ),
        line(
            f"end-to-end LMC within 2 points under every rotation ({', '.join(f'{d:+.0f}°' for d in args.rotations)})",
            rot("e2e"),
        ),
        line("mapper-level LMC within 2 points under every rotation", rot("mapper")),
        line(
            "pinch success ≥ 90 % with the classifier",
            {h: r["pinch"]["with"]["success"] >= 0.9 for h, r in base.items() if "pinch" in r},
        ),
        line(
            "the same on the pairs the robot can close",
            {h: r["pinch"]["with"]["reachable_success"] >= 0.9 for h, r in base.items() if "pinch" in r},
        ),
    ]


def hand_rules(bench: Bench, hands: list[str]) -> str:
    """The sentence naming where the robot anchors and the human-like table differ from the URDF's full range."""
    from lerobot_anydexrt.hands.samplers import human_like_limits
    from lerobot_anydexrt.retarget.robot_anchors import LATERAL, anchor_kinds

    bending_only, limited = [], []
    for name in hands:
        hand = bench.hand(name)
        lower, upper = human_like_limits(hand)
        bending_only += [f"{name} {f}" for f in hand.fingers if LATERAL not in anchor_kinds(hand, f)]
        limited += [
            f"{name} {f}"
            for f in hand.fingers
            if any(lower[j] > hand.lower[j] or upper[j] < hand.upper[j] for j in hand.roles[f].abduction)
        ]
    return (
        f"Robot anchors: bending only on fingers without a lateral joint ({', '.join(bending_only) or 'none'}); "
        "finger abduction in the human-like table and the lateral anchors within the spec's `abduction_limit_deg` "
        f"of neutral, narrower than the URDF on {', '.join(limited) or 'no finger'} "
        "(`hands/samplers.human_like_limits`)."
    )


def report(bench: Bench, results: dict, peers: dict, args: argparse.Namespace, started: float, load: tuple) -> str:
    lines = [
        "# The retargeter against issue 3's quality bar (held-out simulated operators)",
        "",
        f"Generated by `{' '.join([Path(sys.executable).name, *sys.argv])}` on {datetime.date.today().isoformat()}; "
        f"machine: {os.cpu_count()} CPU cores ({platform.machine()}), torch {torch.__version__} on 1 thread, numpy "
        f"{np.__version__}; 1-minute load average {load[0]:.1f} at the start and {os.getloadavg()[0]:.1f} at the end "
        f"(shared machine); this invocation {(time.time() - started) / 60:.0f} min; {computed_span(bench.root)}; "
        f"frame rule version {FRAME_RULE_VERSION}; code fingerprint {code_fingerprint()} "
        f"(`provenance.code_fingerprint`, git {git_commit()}).",
        "",
        f"Training: simulated operator {TRAIN_OPERATOR}, {len(bench.train_human)} glove frames (trajectory sampler: "
        "synergies, single-digit sweeps, held pinches) and its anchors; `TrainConfig` defaults "
        f"({bench.config(0).total_steps} steps) with a {args.table}-sample human-like table. Test: operators "
        f"{', '.join(map(str, TEST_OPERATORS))}, {len(bench.test_human)} frames, {len(bench.pick)} sampled for the "
        "perturbation metrics (eps 5 mm, 4 random directions per finger). Mapper level = mapped targets with the "
        "frame of the nearest robot sample; end to end = FK of the solved joints (with the pinch snap, the default "
        "pipeline, unless a column says otherwise). Each test operator's hand is scaled about the wrist to the "
        "training hand's palm length (the retargeter's size match, `Retargeter.set_operator`; factors "
        f"{', '.join(f'{f:.3f}' for f in bench.size_factors)}), for every method alike; the last section shows it "
        "off.",
        "",
        f"Defaults that matter here: the recording is trained at hand sizes {list(bench.config(0).hand_scales)} "
        "(`TrainConfig.hand_scales`; other operators are matched in size instead), each human sample moved by "
        f"Gaussian noise of {bench.config(0).constants.input_jitter:g} of its finger's half range at every step "
        "(`TrainingConstants.input_jitter`), each finger normalised in its cloud's principal axes "
        "(`retarget/normalization.py`); the contact classifier is trained on the recording's own pinch labels with "
        f"{bench.config(0).constants.contact_steps_per_step} steps of {bench.config(0).constants.contact_batch} per "
        "mapper step, class-balanced, on augmented batches (shift "
        f"{1000 * bench.config(0).constants.contact_shift_m:.0f} mm, scale "
        f"±{100 * bench.config(0).constants.contact_scale:.0f} %, thumb-finger vector turned at random; "
        "`retarget/contact_augmentation.py`), and the classifier kept is the moving average of its weights with a "
        f"time constant of {bench.config(0).constants.contact_average:g} of its steps (decay "
        f"{bench.config(0).contact_decay:g} per step, `TrainingConstants.contact_average`). "
        + hand_rules(bench, args.hands),
        "",
        "## Motion consistency, seed 0 (bar: mapper LMC ≥ 90; end-to-end LMC above dex-retargeting)",
        "",
        "| hand | mapper GMC / LMC | end-to-end GMC / LMC | e2e LMC without pinch snap (snap fires on) | e2e LMC "
        "on-manifold dirs | zero responses e2e | mapped / robot extent mm (mean over fingers) | anchor error mm "
        "(thumb, mean) | dex-retargeting e2e LMC | AnyDexRT e2e LMC, same frames (without the snap) |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in args.hands:
        r = results.get((hand, 0, 0.0))
        if r is None:
            lines.append(f"| {hand} | not run | | | | | | | | |")
            continue
        peer, ours = peers.get(hand, {}), r.get("peer_ours", {})
        lines.append(
            f"| {hand} | {f1(r['mapper']['gmc'])} / {f1(r['mapper']['lmc'])} | {f1(r['e2e']['gmc'])} / "
            f"{f1(r['e2e']['lmc'])} | {f1(r.get('e2e_no_snap', {}).get('lmc'))} "
            f"({100 * r.get('e2e_no_snap', {}).get('firing', np.nan):.0f} % of frames) | "
            f"{f1(r.get('on_manifold', {}).get('lmc'))} | {100 * np.mean(r['e2e']['zero']):.0f} % | "
            f"{np.mean(r['mapped_extent_mm']):.0f} / {np.mean(r['robot_extent_mm']):.0f} | "
            f"{r['anchor_error_mm'][0]:.1f}, {np.mean(r['anchor_error_mm']):.1f} | {f1(peer.get('lmc'))} "
            f"(n={peer.get('n', 0)}) | {f1(ours.get('lmc'))} ({f1(r.get('peer_ours_no_snap', {}).get('lmc'))}) |"
        )
    lines += ["", *verdicts(results, peers, args), "", "Per-finger LMC (seed 0), thumb first:", ""]
    for hand in args.hands:
        r = results.get((hand, 0, 0.0))
        if r is not None:
            lines.append(
                f"- {hand}: mapper {[round(v, 1) for v in r['mapper']['per_finger_lmc']]}, end to end "
                f"{[round(v, 1) for v in r['e2e']['per_finger_lmc']]}"
            )
    lines += [
        "",
        f"## Stability over seeds 0-{args.seeds - 1} "
        "(bar: LMC std ≤ 0.5, mapped-tip spread ≤ 2 mm; every std a sample std, ddof 1)",
        "",
        "| hand | seeds done | mapper LMC mean ± std | e2e LMC mean ± std | mapped-tip spread mm |",
        "|---|---|---|---|---|",
    ]
    for hand in args.hands:
        runs = [results[(hand, s, 0.0)] for s in range(args.seeds) if (hand, s, 0.0) in results]
        if len(runs) < 2:
            lines.append(f"| {hand} | {len(runs)} | – | – | – |")
            continue
        m, e = np.array([x["mapper"]["lmc"] for x in runs]), np.array([x["e2e"]["lmc"] for x in runs])
        lines.append(
            f"| {hand} | {len(runs)} | {m.mean():.1f} ± {m.std(ddof=1):.2f} | {e.mean():.1f} ± {e.std(ddof=1):.2f} | "
            f"{spread_mm(runs):.2f} |"
        )
    lines += [
        "",
        "## Rotation about y of training and test data (bar: LMC within 2 points of the unrotated one)",
        "",
        "| hand | " + " | ".join(f"{d:+.0f}° mapper / e2e LMC (Δ e2e)" for d in ROTATIONS) + " |",
        "|---|" + "---|" * len(ROTATIONS),
    ]
    for hand in args.hands:
        base = results.get((hand, 0, 0.0))
        cells = []
        for d in ROTATIONS:
            r = results.get((hand, 0, d))
            cells.append(
                "not run"
                if r is None or base is None
                else f"{f1(r['mapper']['lmc'])} / {f1(r['e2e']['lmc'])} ({r['e2e']['lmc'] - base['e2e']['lmc']:+.1f})"
            )
        lines.append(f"| {hand} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "## Pinch on true pinch frames, through the glove's pinch gap (bar: ≥ 90 % with the classifier, clearly "
        "lower without)",
        "",
        "Success over every pinching pair, per pair (thumb-index first), and over the pairs this robot can close at "
        "all (its pinch templates reach < 1 cm; the others are a limit of the hand, not of the retargeter). False "
        "alarms: frames where the classifier fires although no pair is within 1.5 cm / every pair is beyond 3 cm.",
        "",
        "| hand | pinching pairs | glove-measured gap median mm | success with classifier | per pair | on the pairs "
        "the robot can close | without the classifier | robot gap median mm with / without | false alarms: no pair < "
        "1.5 cm / all > 3 cm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in args.hands:
        p = results.get((hand, 0, 0.0), {}).get("pinch")
        if p:
            closable = [
                f"{100 * v:.0f}" + ("" if ok else " (cannot close)")
                for v, ok in zip(p["with"]["per_pair"], p["reachable_pairs"])
            ]
            lines.append(
                f"| {hand} | {p['with']['n']} | {p['glove_gap_median_mm']:.1f} | {100 * p['with']['success']:.0f} % "
                f"| {', '.join(closable)} | {100 * p['with']['reachable_success']:.0f} % | "
                f"{100 * p['without']['success']:.0f} % | {p['with']['median_mm']:.1f} / "
                f"{p['without']['median_mm']:.1f} | {100 * p['false_alarm']:.0f} % / "
                f"{100 * p['false_alarm_far']:.0f} % |"
            )
    lines += [
        "",
        "## Solver variants (seed 0): blend of the nearest samples, nearest sample, continuity",
        "",
        "End-to-end LMC (perturbation protocol) with and without the pinch snap and its zero responses, the median "
        "distance of the solved fingertip to its mapped target (snap off), pinch success with the classifier, and "
        f"on the first {args.f2f_frames} test frames (120 Hz trajectory, stateful `retarget`) frame-to-frame LMC, "
        "joint jumps and the median thread time per frame (batch 1, one thread; the machine's other jobs inflate "
        "it: docs/bench-latency.md times the default against the nearest sample on a quiet core).",
        "",
        "| hand | solver | e2e LMC (no snap) | zero responses | target error mm | pinch success | frame-to-frame LMC "
        "| f2f zero responses | joint jump median / p99 rad | µs per frame |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for hand in args.hands:
        for name, c in results.get((hand, 0, 0.0), {}).get("solvers", {}).items():
            lines.append(
                f"| {hand} | {name} | {f1(c['lmc'])} ({f1(c['lmc_no_snap'])}) | {100 * c['zero']:.0f} % | "
                f"{c['target_error_mm']:.2f} | {100 * c['pinch']:.0f} % | {f1(c['f2f_lmc'])} | "
                f"{100 * c['f2f_zero']:.0f} % | {c['jump_median_rad']:.3f} / {c['jump_p99_rad']:.3f} | "
                f"{c['latency_us']:.0f} |"
            )
    lines += [
        "",
        "## The operator size match (seed 0)",
        "",
        "LMC on the same test frames with each operator's hand as the glove measured it, without scaling it to the "
        "training hand's palm length (`human/hand_size.py`).",
        "",
        "| hand | mapper LMC with / without | end-to-end LMC with / without |",
        "|---|---|---|",
    ]
    for hand in args.hands:
        r = results.get((hand, 0, 0.0), {})
        if "without_size_match" in r:
            off = r["without_size_match"]
            lines.append(
                f"| {hand} | {f1(r['mapper']['lmc'])} / {f1(off['mapper'])} | {f1(r['e2e']['lmc'])} / "
                f"{f1(off['e2e'])} |"
            )
    lines += [
        "",
        "## Optional damped IK on top of the solver's answer (seed 0; off by default)",
        "",
        "`SolverConfig.ik_iters` damped least-squares steps per finger towards the mapped target (finite-difference "
        "Jacobian of the hand model). Target error: median distance of the solved fingertip to its mapped target; "
        "latency: median thread time of `Retargeter.retarget` (batch 1, one thread) on the first "
        f"{args.ik_latency_frames} test frames (0 steps: the default solver's row above, {args.f2f_frames} frames).",
        "",
        "| hand | IK steps | e2e LMC | e2e LMC without snap | zero responses | target error mm | latency µs |",
        "|---|---|---|---|---|---|---|",
    ]
    for hand in args.hands:
        for iters, c in results.get((hand, 0, 0.0), {}).get("ik", {}).items():
            lines.append(
                f"| {hand} | {iters} | {f1(c['lmc'])} | {f1(c['lmc_no_snap'])} | {100 * c['zero']:.0f} % | "
                f"{c['target_error_mm']:.2f} | {c['latency_us']:.0f} |"
            )
    lines.append("")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="two hands, two seeds, ±90° only, small sizes (minutes)")
    parser.add_argument("--hands", nargs="+", choices=HANDS, default=list(HANDS))
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--rotations", type=float, nargs="*", default=list(ROTATIONS))
    parser.add_argument("--n", type=int, default=300, help="test frames for the perturbation metrics")
    parser.add_argument(
        "--peer-n", type=int, default=300, help="test frames for dex-retargeting, a subset of --n (3-12 ms per solve)"
    )
    parser.add_argument("--train-frames", type=int, default=5000)
    parser.add_argument("--test-frames", type=int, default=1500, help="frames per test operator")
    parser.add_argument("--f2f-frames", type=int, default=1000)
    parser.add_argument("--ik-latency-frames", type=int, default=100, help="frames timed for the optional IK (ms each)")
    parser.add_argument("--spread-points", type=int, default=200)
    parser.add_argument("--table", type=int, default=100_000, help="robot sample table size")
    parser.add_argument("--steps", type=int, default=0, help="training steps (0: TrainConfig's default)")
    parser.add_argument("--cache", default=str(cache_dir() / "bench_retargeter" / code_fingerprint()))
    parser.add_argument("--out", default="docs/retargeter.md")
    args = parser.parse_args()
    if args.quick:
        args.hands = args.hands if "--hands" in sys.argv else ["wuji", "inspire"]
        args.seeds, args.rotations, args.n, args.peer_n = 2, [90.0], 100, 100
        args.train_frames, args.test_frames, args.f2f_frames, args.table, args.steps = 2000, 500, 300, 20_000, 60
        args.ik_latency_frames = 20
        args.cache = args.cache + "-quick" if "--cache" not in sys.argv else args.cache
        args.out = args.out if "--out" in sys.argv else str(Path(args.out).with_name("retargeter-quick.md"))
    torch.set_num_threads(1)
    started, load = time.time(), os.getloadavg()
    bench = Bench(args)
    results: dict = {}
    peers: dict = {}
    # Most informative first, so an interrupted (and later resumed) run reports every hand on every bar
    # early: seed 0; then rotations and seeds in rounds (the largest rotations and seeds 1-2 first).
    rounds = [
        [d for d in args.rotations if abs(d) >= 90],
        list(range(1, min(3, args.seeds))),
        [d for d in args.rotations if abs(d) < 90],
        list(range(3, args.seeds)),
    ]
    jobs = [(h, 0, 0.0) for h in args.hands]
    for k, items in enumerate(rounds):
        jobs += [(h, 0, float(d)) if k % 2 == 0 else (h, int(d), 0.0) for d in items for h in args.hands]
    for hand in args.hands:
        peers[hand] = bench.peer(hand)
    for job in jobs:
        results[job] = bench.result(*job)
        Path(args.out).write_text(report(bench, results, peers, args, started, load), encoding="utf-8")
    print(report(bench, results, peers, args, started, load))


if __name__ == "__main__":
    main()
