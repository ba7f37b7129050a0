"""Where end-to-end motion consistency is lost: by reach error (targets the robot can reach against those it
cannot), or by finger beside the vector optimizer.

Per hand, the artifact of the pinch study (`bench.pinch_study.artifact`: simulated operator 0, seed 0) is scored
on the validation operators 1-4 (ε = 5 mm, 4 random directions).
- `--by reach` (contact refinement off): each (frame, finger) is binned by its reach error, the distance from the
  solved fingertip (FK of `retarget_batch`) to the mapped target; per bin, mapper and end-to-end GMC / LMC of that
  finger on those frames, pooled over fingers by their frame counts. A loss confined to the far bins is the mapper
  sending targets outside the robot's reach, not the solver missing reachable ones.
- `--by finger`: per robot finger, end-to-end GMC / LMC with the refinement on and off, the mapper's own and
  dex-retargeting's vector optimizer's on the same frames, with the share of zero responses. A finger whose GMC and
  LMC trade against each other between methods has a tip frame that disagrees with the human's.
- `--by frame` (true pinch frames): per robot finger, end-to-end LMC with the refinement on, the same responses
  scored in the tip frames of the refinement-off solution, and LMC off, with the median angle between the two
  solutions' tip frames. Where the middle figure is the off one, what the refinement costs in LMC is the tip's
  frame turning as the pair closes, not the motion it passes on.
- `--by tangent` (refinement off): per one-joint finger (its tip moves on a curve), the end-to-end GMC beside
  the most a response along the curve can score (|cos(d, t)|, t the curve's tangent at the solved joints), that
  bound with the sign of the mapped motion along t, and how often the mapped motion and the robot's response go
  against the human's along t. A finger at the signed bound loses nothing in the solver: what it loses is the
  mapper sending the motion the wrong way along the curve.

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_reachability.py \
        --hands wuji allegro leap xhand shadow inspire ability --cache /tmp/pinch_cache [--by finger | frame | tangent]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter
from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.metrics import end_to_end, motion_consistency
from lerobot_anydexrt.retarget.evaluation import mapper_response
from lerobot_anydexrt.settings import cache_dir

BINS_MM = ((0.0, float("inf")), (0.0, 1.0), (1.0, 5.0), (5.0, float("inf")))  # all frames first
MIN_FRAMES = 5  # a finger's bin with fewer frames is left out of the pooled figure
TANGENT_EPS_M = 0.005  # the perturbation of `--by tangent`, the metrics' ε
_FD_RAD = 1e-3  # joint step of the curve's tangent (finite difference)


def reach_error(r, tips: np.ndarray) -> np.ndarray:
    """(N, F) distance from each solved fingertip to its mapped target, refinement off (metres)."""
    solved, _ = r.hand.forward(r.retarget_batch(tips))
    return np.linalg.norm(np.asarray(solved) - r.map_fingertips(tips), axis=-1)


def scored_frames(r, val, size: pinch_study.StudySize) -> tuple[np.ndarray, np.ndarray]:
    """The validation tips and frames the study scores for `r`'s hand (the pinch study's "all" subset)."""
    pick = pinch_study.subsets(r.hand, val, size)["all"]
    return val.tips[pick], val.frames[pick]


def binned(r, tips: np.ndarray, frames: np.ndarray) -> list[dict[str, float]]:
    """Per reach-error bin: its share of (frame, finger) pairs and the pooled mapper / end-to-end GMC, LMC."""
    levels = {"mapper": mapper_response(r), "e2e": end_to_end(r, r.hand)}
    err_mm = 1000 * reach_error(r, tips)
    rows = []
    for lo, hi in BINS_MM:
        inside = (err_mm >= lo) & (err_mm < hi)
        sums = {f"{level} {m}": 0.0 for level in levels for m in ("gmc", "lmc")}
        counted = 0
        for j in range(err_mm.shape[1]):
            pick = np.flatnonzero(inside[:, j])
            if len(pick) < MIN_FRAMES:
                continue
            for level, respond in levels.items():
                res = motion_consistency(respond, tips[pick], frames[pick])
                sums[f"{level} gmc"] += len(pick) * res.per_finger_gmc[j]
                sums[f"{level} lmc"] += len(pick) * res.per_finger_lmc[j]
            counted += len(pick)
        rows.append({"share": inside.mean(), **{k: v / counted if counted else float("nan") for k, v in sums.items()}})
    return rows


def by_reach(names: list[str], cache: Path, size: pinch_study.StudySize, train, val) -> None:
    bins = " | ".join(f"{lo:g}-{hi:g} mm" for lo, hi in BINS_MM[1:])
    print("Each cell: share of (frame, finger) pairs: mapper / e2e GMC, mapper / e2e LMC (%).\n")
    print(f"| hand | all frames | {bins} |")
    print("|---|" + "---|" * len(BINS_MM))
    for name in names:
        r, _ = pinch_study.artifact(name, cache, size, train)
        r.use_contact = False
        tips, frames = scored_frames(r, val, size)
        cells = [
            f"{100 * b['share']:.0f} %: {b['mapper gmc']:.1f} / {b['e2e gmc']:.1f}, {b['mapper lmc']:.1f} / "
            f"{b['e2e lmc']:.1f}"
            for b in binned(r, tips, frames)
        ]
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)


def _header(caption: str, columns: str) -> None:
    """A caption and a markdown table's header of `columns` ("a|b|c")."""
    names = columns.split("|")
    print(f"{caption}\n")
    print("| " + " | ".join(names) + " |")
    print("|" + "---|" * len(names))


def by_finger(names: list[str], cache: Path, size: pinch_study.StudySize, train, val) -> None:
    _header("Each cell: GMC / LMC (%), zero responses end to end in brackets.", "hand|finger|on|off|mapper|vector")
    for name in names:
        r, _ = pinch_study.artifact(name, cache, size, train)
        tips, frames = scored_frames(r, val, size)
        responses = {
            "on": end_to_end(pinch_study.with_contact(r, True), r.hand),
            "off": end_to_end(pinch_study.with_contact(r, False), r.hand),
            "mapper": mapper_response(r),
            "vector": end_to_end(OptimizationRetargeter(r.hand, "vector").retarget, r.hand),
        }
        results = {k: motion_consistency(respond, tips, frames) for k, respond in responses.items()}
        for j, finger in enumerate(r.hand.fingers):
            cells = []
            for k, res in results.items():
                zero = "" if k == "mapper" else f" ({100 * res.zero_response[j]:.0f} %)"
                cells.append(f"{res.per_finger_gmc[j]:.1f} / {res.per_finger_lmc[j]:.1f}{zero}")
            print(f"| {name} | {finger} | " + " | ".join(cells) + " |", flush=True)


def by_frame(names: list[str], cache: Path, size: pinch_study.StudySize, train, val) -> None:
    _header(
        "Each cell: end-to-end LMC (%) on true pinch frames; median turn of the tip frame, off -> on.",
        "hand|finger|on|on, in the off solution's frames|off|frame turn",
    )
    for name in names:
        r, _ = pinch_study.artifact(name, cache, size, train)
        pick = pinch_study.subsets(r.hand, val, size)["pinch"]
        tips, frames = val.tips[pick], val.frames[pick]
        on = end_to_end(pinch_study.with_contact(r, True), r.hand)
        off = end_to_end(pinch_study.with_contact(r, False), r.hand)

        def on_in_off_frames(x, state, with_frames, on=on, off=off):
            moved, _, state = on(x, state, False)
            return moved, (off(x, None, True)[1] if with_frames else None), state

        results = [motion_consistency(respond, tips, frames) for respond in (on, on_in_off_frames, off)]
        closed, opened = on(tips, None, True)[1], off(tips, None, True)[1]  # (N, F, 3, 3)
        cos = (np.einsum("nfij,nfij->nf", closed, opened) - 1.0) / 2.0  # cos of the rotation angle
        turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
        for j, finger in enumerate(r.hand.fingers):
            cells = " | ".join(f"{res.per_finger_lmc[j]:.1f}" for res in results)
            print(f"| {name} | {finger} | {cells} | {np.median(turn[:, j]):.0f}° |", flush=True)


def by_tangent(names: list[str], cache: Path, size: pinch_study.StudySize, train, val) -> None:
    _header(
        "Each cell: one random direction per frame and finger, ε = 5 mm, refinement off.",
        "hand|finger|e2e GMC|bound along the curve|bound, mapped sign|mapped sign wrong|response wrong",
    )
    rng = np.random.default_rng(size.seed)
    for name in names:
        r, _ = pinch_study.artifact(name, cache, size, train)
        r.use_contact = False
        tips, _ = scored_frames(r, val, size)
        q = r.retarget_batch(tips)
        solved, mapped = np.asarray(r.hand.forward(q)[0]), r.map_fingertips(tips)
        for j, finger in enumerate(r.hand.fingers):
            joints = r.solver.own[j]
            if len(joints) != 1:
                continue
            d = rng.normal(size=(len(tips), 3))
            d /= np.linalg.norm(d, axis=1, keepdims=True)
            moved = tips.copy()
            moved[:, j] += TANGENT_EPS_M * d
            response = np.asarray(r.hand.forward(r.retarget_batch(moved, q))[0])[:, j] - solved[:, j]
            motion = r.map_fingertips(moved)[:, j] - mapped[:, j]
            bent = q.copy()
            bent[:, joints] += np.where(q[:, joints] + _FD_RAD <= r.hand.upper[joints], _FD_RAD, -_FD_RAD)
            t = np.asarray(r.hand.forward(bent)[0])[:, j] - solved[:, j]
            t /= np.linalg.norm(t, axis=1, keepdims=True)
            along = (d * t).sum(1)
            mapped_sign = np.sign((motion * t).sum(1) * along)
            response_sign = np.sign((response * t).sum(1) * along)
            gmc = (d * response).sum(1) / np.maximum(np.linalg.norm(response, axis=1), 1e-12)
            print(
                f"| {name} | {finger} | {100 * gmc.mean():.1f} | {100 * np.abs(along).mean():.1f} | "
                f"{100 * (np.abs(along) * mapped_sign).mean():.1f} | {100 * (mapped_sign < 0).mean():.0f} % | "
                f"{100 * (response_sign < 0).mean():.0f} % |",
                flush=True,
            )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", default=["wuji"])
    parser.add_argument("--by", choices=("reach", "finger", "frame", "tangent"), default="reach")
    parser.add_argument("--samples", type=int, help="validation frames scored per hand (150 by reach, 100 otherwise)")
    parser.add_argument("--cache", default=str(cache_dir() / "pinch_study"), help="the pinch study's artifact cache")
    args = parser.parse_args()
    torch.set_num_threads(1)
    samples = args.samples or (150 if args.by == "reach" else 100)
    size = pinch_study.StudySize(motion_samples=samples)
    train = pinch_study.training_data(size)
    val = pinch_study.datasets(size, operator_palm_length(train[0].keypoints), None)["validation"][0]
    study = {"reach": by_reach, "finger": by_finger, "frame": by_frame, "tangent": by_tangent}[args.by]
    study(args.hands, Path(args.cache), size, train, val)


if __name__ == "__main__":
    main()
