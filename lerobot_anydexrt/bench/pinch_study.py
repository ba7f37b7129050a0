"""The pinch-heavy study: does the robot keep pinches closed *and* follow the operator's motion inside them?

Data (`datasets`): simulated operators holding pinches that roll, slide, press or move one digit against
the other (`recording.record(sampler="pinch_motion")`, measured by the `manus` glove model), and the shared
real recording (`mediapipe_video_right.npz`, when present). Simulated operators 1-4 are the validation set,
5-7 the test set; every setting of the method is chosen on validation, and the page reports both, labelled.
Each hand's artifact for the simulated operators is trained once on operator 0's ordinary session
(`TRAINING_OPERATOR`), as every other benchmark trains it, and each operator is scaled to the training hand's
palm first (the retargeter's size match). The real recording is another operator, whose poses lie outside
operator 0's (tips 2-5 cm from its cloud): as a user calibrates on their own motion, its first half trains a
second artifact (anchors approximated from it, `approximate_human_anchors`) and its second half is test data,
with no setting chosen on it.

Figures per hand and data set (`evaluate`): end-to-end GMC / LMC with the contact refinement on and off on
all frames and on true pinch frames alone; pinch success (robot gap < 1 cm) and median robot gap on true
pinch frames of the pairs the robot can close; false closures (robot pair < 1 cm) on frames whose human pair
is more than 3 cm apart; dex-retargeting's vector optimizer (offline protocol) on the same frames.
"""

from __future__ import annotations

import dataclasses
import datetime
import hashlib
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lerobot_anydexrt.frames import FINGERS

if TYPE_CHECKING:
    from lerobot_anydexrt.human.data import HumanData

HANDS = ("wuji", "allegro", "leap", "xhand", "shadow", "inspire", "ability")
TRAINING_OPERATOR = 0
SIM_SPLITS = {"validation": (1, 2, 3, 4), "test": (5, 6, 7)}
REAL_RECORDING = Path("human") / "mediapipe_video_right.npz"  # under the shared test-data folder
FAR_M = 0.03  # a human pair this far apart must not close on the robot
TRUE_PINCH_M = 0.015  # `metrics.pinch.HUMAN_PINCH_M`: a pinch frame by the true tips
ROBOT_CLOSED_M = 0.01  # `metrics.pinch.ROBOT_SUCCESS_M`


@dataclass(frozen=True)
class StudySize:
    """How much data the study scores (the defaults are the page's; `quick` for a smoke run)."""

    train_frames: int = 5000
    frames_per_operator: int = 600
    motion_samples: int = 150  # samples of the perturbation metrics, per subset (all / pinch frames)
    seed: int = 0

    @classmethod
    def quick(cls) -> StudySize:
        return cls(train_frames=2000, frames_per_operator=400, motion_samples=40)


@dataclass(frozen=True)
class Recording:
    """One split's frames of one source: glove-measured tips (N, 5, 3), frames, true tips (N, 5, 3)."""

    name: str
    tips: np.ndarray
    frames: np.ndarray
    true_tips: np.ndarray
    simulated: bool


def shared_real_recording() -> Path | None:
    """The shared real recording, next to the hand-asset folder (`ANYDEXRT_HAND_DIR/../human/`), if present."""
    from lerobot_anydexrt.settings import hand_asset_dir

    hands = hand_asset_dir()
    path = None if hands is None else Path(hands).parent / REAL_RECORDING
    return path if path is not None and path.is_file() else None


def training_data(size: StudySize):
    """Operator 0's ordinary session and anchors (what every artifact of this study is trained on)."""
    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.glove import SimulatedGlove
    from lerobot_anydexrt.human.operator import SimulatedOperator
    from lerobot_anydexrt.human.recording import record

    op = SimulatedOperator.create(TRAINING_OPERATOR)
    human = record(op, size.train_frames, seed=size.seed).measured
    glove = SimulatedGlove(op, seed=size.seed)
    rng = np.random.default_rng([size.seed, op.index, op.population_seed, 1])
    return human, human_anchors(op, rng, glove.keypoints)


def datasets(size: StudySize, train_palm_m: float, real: HumanData | None) -> dict[str, list[Recording]]:
    """Per split, the pinch-heavy simulated operators (one recording, all operators of the split, each scaled
    to the training hand's palm `train_palm_m`); the test split also holds the real recording's second half."""
    from lerobot_anydexrt.human.data import concat, scaled
    from lerobot_anydexrt.human.hand_size import operator_palm_length
    from lerobot_anydexrt.human.operator import SimulatedOperator
    from lerobot_anydexrt.human.recording import record

    out: dict[str, list[Recording]] = {}
    for split, indices in SIM_SPLITS.items():
        parts = []
        for k in indices:
            human = record(
                SimulatedOperator.create(k), size.frames_per_operator, sampler="pinch_motion", seed=k
            ).measured
            human = dataclasses.replace(human, timestamps=None)  # operators follow each other: no shared clock
            parts.append(scaled(human, train_palm_m / operator_palm_length(human.keypoints)))
        sim = concat(parts)
        out[split] = [
            Recording(
                f"sim operators {indices[0]}-{indices[-1]}", sim.fingertips, sim.frames, sim.true_fingertips, True
            )
        ]
    if real is not None:
        part = real.select(slice(len(real) // 2, None))
        out["test"].append(
            Recording("real recording, second half", part.fingertips, part.frames, part.fingertips, False)
        )
    return out


def real_training_data(real: HumanData | None):
    """The real recording's first half (its operator's calibration session) and anchors approximated for it."""
    from lerobot_anydexrt.retarget.simulated_guidance import approximate_human_anchors

    if real is None:
        return None
    human = real.select(slice(0, len(real) // 2))
    return human, approximate_human_anchors(human)


def _pick(mask: np.ndarray, n: int, seed: int) -> np.ndarray:
    rows = np.flatnonzero(mask)
    if len(rows) <= n:
        return rows
    return np.sort(np.random.default_rng(seed).choice(rows, n, replace=False))


def closable_pairs(templates) -> np.ndarray:
    """Which thumb-finger pairs the robot can close at all (a pinch template with a gap under 1 cm)."""
    return np.array(
        [
            len(p.tips) > 0 and np.linalg.norm(p.tips[:, :3] - p.tips[:, 3:], axis=-1).min() < ROBOT_CLOSED_M
            for p in templates.pairs
        ]
    )


def pinch_figures(retarget, hand, data: Recording, closable: np.ndarray) -> dict[str, Any]:
    """Pinch success, median gap (closable pairs, true pinch frames) and false closures of a retargeter
    run over the recording as a stream (`retarget(tips (N, 5, 3)) -> q (N, D)`)."""
    n_fingers = len(hand.fingers)
    human_gap = np.linalg.norm(data.true_tips[:, 1:n_fingers] - data.true_tips[:, :1], axis=-1)
    tips = np.asarray(hand.fingertips(retarget(data.tips)))
    robot_gap = np.linalg.norm(tips[:, 1:] - tips[:, :1], axis=-1)
    pinching = (human_gap < TRUE_PINCH_M) & closable
    far = human_gap > FAR_M
    per_pair = {
        f"thumb-{FINGERS[j + 1]}": {
            "n": int(pinching[:, j].sum()),
            "success": float((robot_gap[pinching[:, j], j] < ROBOT_CLOSED_M).mean()) if pinching[:, j].any() else None,
            "median_gap_mm": float(np.median(robot_gap[pinching[:, j], j]) * 1000) if pinching[:, j].any() else None,
        }
        for j in range(n_fingers - 1)
    }
    gaps = robot_gap[pinching]
    return {
        "n_pinch": int(pinching.sum()),
        "success": float((gaps < ROBOT_CLOSED_M).mean()) if gaps.size else None,
        "median_gap_mm": float(np.median(gaps) * 1000) if gaps.size else None,
        "per_pair": per_pair,
        "n_far": int(far.sum()),
        "false_closure": float((robot_gap[far] < ROBOT_CLOSED_M).mean()) if far.any() else None,
        "glove_gap_median_mm": float(
            np.median(np.linalg.norm(data.tips[:, 1:n_fingers] - data.tips[:, :1], axis=-1)[pinching]) * 1000
        )
        if gaps.size
        else None,
    }


def motion_figures(retarget, hand, data: Recording, rows: dict[str, np.ndarray]) -> dict[str, Any]:
    """End-to-end GMC / LMC of `retarget(x, state)` on each subset of rows (ε = 5 mm, random directions)."""
    from lerobot_anydexrt.metrics import end_to_end, motion_consistency

    out = {}
    for name, pick in rows.items():
        if len(pick) == 0:
            out[name] = None
            continue
        res = motion_consistency(end_to_end(retarget, hand), data.tips[pick], data.frames[pick])
        out[name] = {"gmc": res.gmc, "lmc": res.lmc, "n": len(pick)}
    return out


def subsets(hand, data: Recording, size: StudySize) -> dict[str, np.ndarray]:
    """The rows scored by the perturbation metrics: a random sample of all frames and of true pinch frames."""
    gap = np.linalg.norm(data.true_tips[:, 1 : len(hand.fingers)] - data.true_tips[:, :1], axis=-1)
    return {
        "all": _pick(np.ones(len(gap), bool), size.motion_samples, size.seed),
        "pinch": _pick((gap < TRUE_PINCH_M).any(-1), size.motion_samples, size.seed + 1),
    }


def stream(r):
    """`retarget(tips (N, 5, 3)) -> q (N, D)` running the stateful runtime frame by frame (hysteresis included)."""

    def run(tips: np.ndarray) -> np.ndarray:
        r.reset()
        return np.stack([r.retarget(t) for t in tips])

    return run


@contextmanager
def contact_switched(r, use: bool) -> Iterator[None]:
    """The retargeter's contact refinement switched on or off inside the block, restored after it."""
    saved, r.use_contact = r.use_contact, use
    try:
        yield
    finally:
        r.use_contact = saved


def with_contact(r, use: bool):
    """The batch protocol (`step_batch`) with the contact refinement switched on or off for the call."""

    def run(x: np.ndarray, state=None):
        with contact_switched(r, use):
            return r.step_batch(x, state)

    return run


def evaluate_anydexrt(r, data: Recording, size: StudySize, closable: np.ndarray) -> dict[str, Any]:
    rows = subsets(r.hand, data, size)
    out: dict[str, Any] = {"closable_pairs": closable.tolist()}
    for label, use in (("on", True), ("off", False)):
        out[label] = {"motion": motion_figures(with_contact(r, use), r.hand, data, rows)}
        with contact_switched(r, use):
            out[label]["pinch"] = pinch_figures(stream(r), r.hand, data, closable)
    out["mapper"] = mapper_lmc(r, data, rows["all"])
    return out


def mapper_lmc(r, data: Recording, pick: np.ndarray) -> dict[str, float]:
    from lerobot_anydexrt.metrics import motion_consistency
    from lerobot_anydexrt.retarget.evaluation import mapper_response

    res = motion_consistency(mapper_response(r), data.tips[pick], data.frames[pick])
    return {"gmc": res.gmc, "lmc": res.lmc}


def evaluate_peer(hand, data: Recording, size: StudySize, closable: np.ndarray) -> dict[str, Any]:
    from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter

    peer = OptimizationRetargeter(hand, "vector")
    rows = subsets(hand, data, size)
    return {
        "motion": motion_figures(peer.retarget, hand, data, rows),
        "pinch": pinch_figures(lambda x: peer.retarget(x), hand, data, closable),
    }


def artifact(hand_name: str, cache: Path, size: StudySize, train, source: str = "sim"):
    """The hand's artifact trained on `train` (operator 0's session, or the real recording's first half when
    `source` is "real"), from `cache` when it is there."""
    from lerobot_anydexrt.errors import ArtifactError
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.contact import ContactConfig
    from lerobot_anydexrt.retarget.training import TrainConfig
    from lerobot_anydexrt.retarget.training import train as train_retargeter

    hand = load_hand(hand_name)
    config = TrainConfig(seed=size.seed, progress=False)
    key = hashlib.sha256(json.dumps(config.to_dict(), sort_keys=True, default=str).encode()).hexdigest()[:8]
    frames = size.train_frames if source == "sim" else "real-first-half"
    path = cache / "artifacts" / f"{hand_name}_s{size.seed}_f{frames}_{key}"
    try:
        cached = Retargeter.load(path, hand)
        cached.use_contact_config(ContactConfig())  # the package's settings, not those it was saved with
        return cached, None
    except ArtifactError:
        pass
    human, anchors = train
    start = time.perf_counter()
    trained = train_retargeter(hand, human, anchors, config)
    seconds = time.perf_counter() - start
    r = Retargeter.from_trained(trained, hand)
    r.save(path)
    return r, seconds


def run(hands: list[str], size: StudySize, cache: Path, log=print) -> dict[str, Any]:
    """Every figure of the study for `hands`; results per hand are cached in `cache/results/`."""
    from lerobot_anydexrt.human.data import load_human
    from lerobot_anydexrt.human.hand_size import operator_palm_length

    (cache / "results").mkdir(parents=True, exist_ok=True)
    train = training_data(size)
    real = shared_real_recording()
    real_data = None if real is None else load_human(real)
    real_train = real_training_data(real_data)
    data = datasets(size, operator_palm_length(train[0].keypoints), real_data)
    results: dict[str, Any] = {}
    for name in hands:
        started = time.perf_counter()
        r_sim, train_s = artifact(name, cache, size, train)
        r_real = artifact(name, cache, size, real_train, source="real")[0] if real_train else None
        closable = closable_pairs(r_sim.templates)  # templates come from the hand's table, not from training
        hand_out: dict[str, Any] = {"train_seconds": train_s}
        for split, recordings in data.items():
            hand_out[split] = {}
            for rec in recordings:
                r = r_sim if rec.simulated else r_real
                peer_path = cache / "results" / f"{name}_{split}_{rec.simulated}_vector_{size.motion_samples}_v2.json"
                if peer_path.is_file():
                    peer = json.loads(peer_path.read_text())
                else:
                    peer = evaluate_peer(r.hand, rec, size, closable)
                    peer_path.write_text(json.dumps(peer))
                hand_out[split][rec.name] = {"anydexrt": evaluate_anydexrt(r, rec, size, closable), "vector": peer}
        results[name] = hand_out
        log(f"{name}: {time.perf_counter() - started:.0f} s")
    return {
        "results": results,
        "data": {split: [dataclasses.asdict(_describe(rec)) for rec in recs] for split, recs in data.items()},
        "real_recording": str(real) if real else None,
    }


@dataclass(frozen=True)
class _Described:
    name: str
    frames: int
    true_pinch_frames: int
    simulated: bool


def _describe(rec: Recording) -> _Described:
    gap = np.linalg.norm(rec.true_tips[:, 1:] - rec.true_tips[:, :1], axis=-1)
    return _Described(rec.name, len(rec.tips), int((gap < TRUE_PINCH_M).any(-1).sum()), rec.simulated)


def provenance(command: str, started: float) -> dict[str, Any]:
    from lerobot_anydexrt.bench.report import machine, versions
    from lerobot_anydexrt.provenance import code_fingerprint

    return {
        "command": command,
        "code_fingerprint": code_fingerprint(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="minutes"),
        "minutes": round((time.time() - started) / 60, 1),
        "machine": machine(),
        "load_average_end": os.getloadavg()[0],
        "versions": versions(),
    }


def compare_variants(hand_name: str, variants: list[dict[str, Any]], size: StudySize, cache: Path) -> list[dict]:
    """Contact-refinement settings (`ContactConfig` fields, `{"mode": "snap"}`, `{"contact": false}` for the
    refinement off) and solver settings (`{"solver": {SolverConfig fields}}`) on the validation split only: the
    measurement behind the default settings (docs/decisions.md, "Contact refinement", "Solver")."""
    from lerobot_anydexrt.human.hand_size import operator_palm_length
    from lerobot_anydexrt.retarget.contact import ContactConfig
    from lerobot_anydexrt.retarget.solver import SolverConfig

    train = training_data(size)
    data = datasets(size, operator_palm_length(train[0].keypoints), None)["validation"]
    r, _ = artifact(hand_name, cache, size, train)
    closable = closable_pairs(r.templates)
    rows = []
    for variant in variants:
        settings = {k: v for k, v in variant.items() if k not in ("mode", "contact", "solver")}
        r.contact_mode = variant.get("mode", "refine")
        r.use_solver(SolverConfig(**variant.get("solver", {})))
        r.use_contact_config(ContactConfig(**settings))
        use = variant.get("contact", True)
        for rec in data:
            motion = motion_figures(with_contact(r, use), r.hand, rec, subsets(r.hand, rec, size))
            with contact_switched(r, use):
                pinch = pinch_figures(stream(r), r.hand, rec, closable)
            rows.append({"variant": variant, "data": rec.name, "motion": motion, "pinch": pinch})
    r.contact_mode = "refine"
    r.use_solver(SolverConfig())
    r.use_contact_config(ContactConfig())
    return rows


# --- the page -----------------------------------------------------------------------------------------
def _gl(m: dict | None) -> str:
    return "n/a" if m is None else f"{m['gmc']:.1f} / {m['lmc']:.1f}"


def _pct(v: float | None) -> str:
    return "n/a" if v is None else f"{100 * v:.1f}"


def _mm(v: float | None) -> str:
    return "n/a" if v is None else f"{v:.1f}"


def verdicts(results: dict[str, Any]) -> list[str]:
    """The issue's bars on the test data, one line per hand (measured, not assumed)."""
    lines = []
    for hand, res in results.items():
        checks = []
        for name, rec in res["test"].items():
            a, v = rec["anydexrt"], rec["vector"]
            for subset in ("all", "pinch"):
                on, off, peer = a["on"]["motion"][subset], a["off"]["motion"][subset], v["motion"][subset]
                if on is None:
                    continue
                within = on["gmc"] >= off["gmc"] - 1 and on["lmc"] >= off["lmc"] - 1
                above = on["gmc"] > peer["gmc"] and on["lmc"] > peer["lmc"]
                checks.append(
                    f"{name} {subset}: on at most 1 below off {'yes' if within else 'no'}, "
                    f"above vector {'yes' if above else 'no'}"
                )
            p = a["on"]["pinch"]
            if p["success"] is not None:
                ok = p["success"] >= 0.95 and p["median_gap_mm"] <= 3
                pairs = {k: v for k, v in p["per_pair"].items() if v["success"] is not None}
                failing = [
                    f"{k} {100 * v['success']:.0f} %"
                    for k, v in pairs.items()
                    if not (v["success"] >= 0.95 and v["median_gap_mm"] <= 3)
                ]
                checks.append(
                    f"{name}: pinch >= 95 % and gap <= 3 mm {'yes' if ok else 'no'} over all pairs, "
                    + (f"not on {', '.join(failing)}" if failing else "on every pair")
                )
            if p["false_closure"] is not None:
                checks.append(f"{name}: false closures <= 1 % {'yes' if p['false_closure'] <= 0.01 else 'no'}")
        lines.append(f"- **{hand}**: " + "; ".join(checks))
    return lines


def render(study: dict[str, Any]) -> str:
    prov = study["provenance"]
    out = [
        "# Pinch-heavy study: closure and motion inside pinches",
        "",
        f"Command: `{prov['command']}`; code fingerprint {prov['code_fingerprint']}; {prov['date']}; "
        f"{prov['minutes']} min on {prov['machine']['processor']} ({prov['machine']['cpu_count']} cores, load "
        f"{prov['load_average_end']:.1f} at the end); seeds: training {study['size']['seed']}, "
        "operator k recorded with seed k.",
        "",
        "Data (`lerobot_anydexrt/bench/pinch_study.py`): for the simulated operators, each hand's artifact is "
        "trained on simulated operator 0's ordinary session and scored on operators that hold pinches while rolling, "
        'sliding, pressing or moving one digit against the other (`record(sampler="pinch_motion")`, manus glove '
        "model), each scaled to operator 0's palm. **Validation** (settings were chosen here) = operators 1-4; "
        "**test** (no choice saw it) = operators 5-7. The shared real recording "
        f"(`{study['real_recording']}`; no ground truth there: its glove tips serve as truth) is another operator: "
        "a second artifact is trained on its first half (the operator's calibration session, anchors approximated "
        "from it) and scored on its second half, test data. True pinch frame: true thumb-finger gap < 15 mm; "
        "success: robot gap < 10 mm, over the pairs the robot can close (a pinch template under 10 mm); false "
        "closure: robot pair < 10 mm on pair-frames whose true human pair is > 30 mm apart. GMC / LMC: end to end "
        f"(FK of solved joints), ε = 5 mm, 4 random directions, {study['size']['motion_samples']} sampled frames per "
        "subset; pinch figures run the stateful runtime over every frame (the vector optimizer: offline, per frame).",
        "",
        "| data | frames | true pinch frames |",
        "|---|---|---|",
    ]
    for split, recs in study["data"].items():
        out += [f"| {split}: {r['name']} | {r['frames']} | {r['true_pinch_frames']} |" for r in recs]
    for split in ("test", "validation"):
        out += [
            "",
            f"## {split.capitalize()} data",
            "",
            "| hand | data | refinement on: all | on: pinch frames | off: all | off: pinch | vector: all "
            "| vector: pinch | mapper |",
            "|---|---|---|---|---|---|---|---|---|",
        ]
        for hand, res in study["results"].items():
            for name, rec in res[split].items():
                a, v = rec["anydexrt"], rec["vector"]
                m = [a["on"]["motion"], a["off"]["motion"], v["motion"]]
                out.append(
                    f"| {hand} | {name} | "
                    + " | ".join(f"{_gl(x['all'])} | {_gl(x['pinch'])}" for x in m)
                    + f" | {_gl(a['mapper'])} |"
                )
        out += [
            "",
            "| hand | data | pinch success % on / off / vector | median robot gap mm on / off / vector "
            "| glove gap mm | false closures % on / off / vector | per pair (on): n, success % |",
            "|---|---|---|---|---|---|---|",
        ]
        for hand, res in study["results"].items():
            for name, rec in res[split].items():
                on, off, vec = rec["anydexrt"]["on"]["pinch"], rec["anydexrt"]["off"]["pinch"], rec["vector"]["pinch"]
                pairs = ", ".join(f"{k} {p['n']} {_pct(p['success'])}" for k, p in on["per_pair"].items() if p["n"])
                out.append(
                    f"| {hand} | {name} | {_pct(on['success'])} / {_pct(off['success'])} / {_pct(vec['success'])} | "
                    f"{_mm(on['median_gap_mm'])} / {_mm(off['median_gap_mm'])} / {_mm(vec['median_gap_mm'])} | "
                    f"{_mm(on['glove_gap_median_mm'])} | "
                    f"{_pct(on['false_closure'])} / {_pct(off['false_closure'])} / {_pct(vec['false_closure'])} | "
                    f"{pairs or 'none'} |"
                )
    out += [
        "",
        "## The issue's bars on test data",
        "",
        "GMC and LMC with the refinement on at most 1 point below the same artifact with it off (a gain passes), both "
        "above the vector optimizer's; pinch success and median gap over all true pinch frames and per pair the "
        "robot can close; false closures.",
        "",
        *verdicts(study["results"]),
        "",
    ]
    out += [f"Contact refinement settings: `{study['contact']}`.", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> None:
    import argparse
    import sys

    import torch

    from lerobot_anydexrt.retarget.contact import ContactConfig
    from lerobot_anydexrt.settings import cache_dir

    parser = argparse.ArgumentParser(description="The pinch-heavy study (docs/bench-pinch.md).")
    parser.add_argument("--hands", nargs="+", choices=HANDS, default=list(HANDS))
    parser.add_argument("--quick", action="store_true", help="small sizes (a smoke run; its figures are not a measure)")
    parser.add_argument("--samples", type=int, default=StudySize.motion_samples, help="frames per perturbation subset")
    parser.add_argument("--cache", default=str(cache_dir() / "pinch_study"))
    parser.add_argument("--out", default="docs/bench-pinch.md")
    parser.add_argument(
        "--variants", help="JSON list of contact settings to compare on validation data, e.g. '[{\"follow\": 0.5}]'"
    )
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    size = StudySize.quick() if args.quick else dataclasses.replace(StudySize(), motion_samples=args.samples)
    if args.variants:
        for row in compare_variants(args.hands[0], json.loads(args.variants), size, Path(args.cache)):
            print(json.dumps(row))
        return
    started = time.time()
    command = "python " + " ".join(sys.argv if argv is None else ["benchmarks/bench_pinch.py", *argv])
    study = run(args.hands, size, Path(args.cache), log=lambda m: print(m, flush=True))
    study |= {"size": dataclasses.asdict(size), "contact": ContactConfig().to_dict()}
    study["provenance"] = provenance(command, started)
    out = Path(args.out)
    out.write_text(render(study), encoding="utf-8")
    out.with_suffix(".json").write_text(json.dumps(study, indent=1), encoding="utf-8")
    print(f"wrote {out} and {out.with_suffix('.json')}")
