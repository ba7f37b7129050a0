"""Why a true pinch is not closed on the robot: the thumb went to another pair, or the pair was not pulled enough.

The pinch study's artifact per hand (`bench.pinch_study.artifact`: simulated operator 0, seed 0) runs the stateful
runtime over the validation operators 1-4 (pinch-heavy, manus glove model). For each thumb-finger pair, its true
pinch frames (true gap < 15 mm) whose robot pair stays 1 cm or more apart are split by the contact state: the thumb's
partner (`ContactState.partner`) is another pair; no pair is pulled; the pair is the partner
but pulled less than 0.9; or it is fully pulled and the robot still cannot close it. Beside each class, the medians
over its frames of every pair's true and glove gaps (mm) and classifier scores.

    ANYDEXRT_HAND_DIR=../shared/hands .venv/bin/python benchmarks/study_pinch_failures.py --hands wuji leap \
        --cache /tmp/pinch_cache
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


def failures(name: str, size: pinch_study.StudySize, cache: Path) -> list[str]:
    """Lines of the page for one hand."""
    train = pinch_study.training_data(size)
    (data,) = pinch_study.datasets(size, operator_palm_length(train[0].keypoints), None)["validation"]
    r, _ = pinch_study.artifact(name, cache, size, train)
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
        f"## {name}",
        "",
        "| pair | true pinches | not closed | class | frames | true gaps mm | glove gaps mm | scores |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for j in range(n_fingers - 1):
        pinch = true_gap[:, j] < pinch_study.TRUE_PINCH_M
        if not pinch.any():
            continue
        missed = pinch & (robot_gap[:, j] >= pinch_study.ROBOT_CLOSED_M)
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
                    f"| {pair} | {pinch.sum()} | {missed.sum()} | {label} | {rows.sum()} | "
                    f"{_mm(np.median(true_gap[rows], 0))} | {_mm(np.median(glove_gap[rows], 0))} | "
                    + " / ".join(f"{v:.2f}" for v in np.median(score[rows], 0))
                    + " |"
                )
        if not missed.any():
            lines.append(f"| {pair} | {pinch.sum()} | 0 | | | | | |")
    return [*lines, ""]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hands", nargs="+", choices=pinch_study.HANDS, default=["wuji", "leap"])
    parser.add_argument("--cache", type=Path, default=cache_dir() / "pinch_study")
    args = parser.parse_args()
    size = pinch_study.StudySize()
    for name in args.hands:
        print("\n".join(failures(name, size, args.cache)))


if __name__ == "__main__":
    main()
