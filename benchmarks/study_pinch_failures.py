"""Why a true pinch is not closed on the robot: the thumb went to another pair, or the pair was not pulled enough.

The pinch study's artifact per hand (`bench.pinch_study.artifact`: simulated operator 0, seed 0) runs the stateful
runtime over the validation operators 1-4 (pinch-heavy, manus glove model); with `--data real`, the artifact trained
on the shared real recording's first half runs over its second half (the study's test data: a diagnosis, choose no
setting on it). Per pair, its holds (runs of consecutive true pinch frames) and the median number of a hold's frames
before the robot pair first closes (under 1 cm; a hold it never closes counts its length). For each pair, its true
pinch frames (true gap < 15 mm) whose robot pair stays 1 cm or more apart are split by the contact state: the thumb's
partner (`ContactState.partner`) is another pair; no pair is pulled; the pair is the partner
but pulled less than 0.9; or it is fully pulled and the robot still cannot close it. Beside each class, the medians
over its frames of every pair's true and glove gaps (mm) and classifier scores.

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_pinch_failures.py --hands wuji leap \
        --cache /tmp/pinch_cache
    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_pinch_failures.py --hands wuji xhand shadow \
        --cache /tmp/pinch_cache --data real
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from lerobot_anydexrt.bench import pinch_study
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.settings import cache_dir

FULL_PULL = 0.9


def _mm(a: np.ndarray) -> str:
    return " / ".join(f"{1000 * v:.0f}" for v in a)


def frames_to_close(pinch: np.ndarray, closed: np.ndarray) -> list[int]:
    """Per hold (a run of True in `pinch` (N,)), how many of its frames pass before `closed` (N,) is first True."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], pinch.astype(int), [0]])))
    out = []
    for start, stop in zip(edges[::2], edges[1::2]):
        hits = np.flatnonzero(closed[start:stop])
        out.append(int(hits[0]) if len(hits) else int(stop - start))
    return out


def scored(name: str, size: pinch_study.StudySize, cache: Path, kind: str):
    """(artifact, recording) of one kind of data: the validation operators, or the real recording's second half."""
    from lerobot_anydexrt.human.data import load_human

    train = pinch_study.training_data(size)
    palm = operator_palm_length(train[0].keypoints)
    if kind == "validation":
        (data,) = pinch_study.datasets(size, palm, None)["validation"]
        return pinch_study.artifact(name, cache, size, train)[0], data
    path = pinch_study.shared_real_recording()
    if path is None:
        raise SystemExit("the shared real recording is not there; set ANYDEXRT_HAND_DIR to ../shared/hands.")
    real = load_human(path)
    data = pinch_study.datasets(size, palm, real)["test"][-1]
    return pinch_study.artifact(name, cache, size, pinch_study.real_training_data(real), source="real")[0], data


def failures(name: str, size: pinch_study.StudySize, cache: Path, kind: str = "validation") -> list[str]:
    """Lines of the page for one hand."""
    r, data = scored(name, size, cache, kind)
    n_fingers = len(r.hand.fingers)
    r.reset()
    joints, weights, partners = [], [], []
    for tips in data.tips:
        joints.append(r.retarget(tips))
        weights.append(r._contact_state.weights.copy())
        partners.append(int(r._contact_state.partner))
    w, partner = np.array(weights), np.array(partners)
    robot = np.asarray(r.hand.fingertips(np.array(joints)))
    robot_gap = np.linalg.norm(robot[:, 1:] - robot[:, :1], axis=-1)
    true_gap = np.linalg.norm(data.true_tips[:, 1:n_fingers] - data.true_tips[:, :1], axis=-1)
    glove_gap = np.linalg.norm(data.tips[:, 1:n_fingers] - data.tips[:, :1], axis=-1)
    score = r.contact(data.tips)
    lines = [
        f"## {name} ({data.name})",
        "",
        "| pair | true pinches | holds, median frames to close | not closed | class | frames | true gaps mm | "
        "glove gaps mm | scores |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for j in range(n_fingers - 1):
        pinch = true_gap[:, j] < pinch_study.TRUE_PINCH_M
        if not pinch.any():
            continue
        missed = pinch & (robot_gap[:, j] >= pinch_study.ROBOT_CLOSED_M)
        entry = frames_to_close(pinch, ~missed)
        holds = f"{len(entry)}, {np.median(entry):.0f}"
        classes = {
            "thumb's partner another pair": missed & (partner >= 0) & (partner != j),
            "no pair pulled": missed & (partner < 0),
            f"partner, pulled < {FULL_PULL}": missed & (partner == j) & (w[:, j] < FULL_PULL),
            "partner, fully pulled": missed & (partner == j) & (w[:, j] >= FULL_PULL),
        }
        pair = f"thumb-{r.hand.fingers[j + 1]}"
        for label, rows in classes.items():
            if rows.any():
                lines.append(
                    f"| {pair} | {pinch.sum()} | {holds} | {missed.sum()} | {label} | {rows.sum()} | "
                    f"{_mm(np.median(true_gap[rows], 0))} | {_mm(np.median(glove_gap[rows], 0))} | "
                    + " / ".join(f"{v:.2f}" for v in np.median(score[rows], 0))
                    + " |"
                )
        if not missed.any():
            lines.append(f"| {pair} | {pinch.sum()} | {holds} | 0 | | | | | |")
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", choices=pinch_study.HANDS, default=["wuji", "leap"])
    parser.add_argument("--cache", type=Path, default=cache_dir() / "pinch_study")
    parser.add_argument("--data", choices=("validation", "real"), default="validation")
    args = parser.parse_args()
    size = pinch_study.StudySize()
    for name in args.hands:
        print("\n".join(failures(name, size, args.cache, args.data)))


if __name__ == "__main__":
    main()
