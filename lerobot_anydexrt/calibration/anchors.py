"""Anchor collection (appendix D): the target poses to imitate, their pictures, and P1 captures.

For each digit the operator holds K0 lateral-rotation poses and K0 bending poses (beta1 = beta2 = lambda
beta3), the targets `human.anchors.anchor_poses` defines. Bending the thumb that way is hard to define, so
the thumb's bending picture shows the robot thumb's own bending trajectory (`retarget.robot_anchors`) at
the same parameter t, as the paper does. Each capture keeps all five held fingertips and the t of its
target: an `AnchorSet`, which P2 (interpolation) and P3 (robot partners, `robot_anchors.anchor_pairs`)
turn into training pairs.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lerobot_anydexrt.calibration.capture import Window
from lerobot_anydexrt.calibration.prompter import Step
from lerobot_anydexrt.calibration.render import render_human_pose, render_robot_thumb
from lerobot_anydexrt.calibration.settings import CalibrationSettings
from lerobot_anydexrt.calibration.store import CalibrationError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.anchors import ANCHOR_TYPES, AnchorSet, anchor_poses
from lerobot_anydexrt.human.operator import SimulatedOperator
from lerobot_anydexrt.human.skeleton import HandSkeleton
from lerobot_anydexrt.retarget.robot_anchors import BENDING, LATERAL, anchor_configurations

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

_WORDS = {
    LATERAL: "Lay your hand flat, {finger} straight, and rotate it sideways to match the picture ({k}/{n}).",
    BENDING: "Keep the {finger} in the palm's plane and bend it like the picture: both inner joints equally, the tip "
    "joint less ({k}/{n}).",
}
_THUMB_BENDING = "Bend your thumb like the robot thumb in the picture ({k}/{n}); an approximate match is fine."
# Shortest span (metres) of a digit's captured anchor poses that still says where that digit goes.
MIN_ANCHOR_SPAN_M = 0.005


def average_operator() -> SimulatedOperator:
    """The average adult hand, on which the target pictures are drawn."""
    return SimulatedOperator(
        index=0, population_seed=0, skeleton=HandSkeleton.from_anthropometry(), dip_pip_ratio=2.0 / 3.0
    )


def anchor_prompts(hand: HandModel, settings: CalibrationSettings, image_dir: Path, render: bool = True) -> list[Step]:
    """One step per anchor pose, with its target joint angles and a rendered picture (cached by content).

    `render=False` skips the pictures (the headless simulated operator imitates the joint angles directly).
    """
    average = average_operator()
    n, lam = settings.anchor_count, settings.anchor_lambda
    targets = {kind: anchor_poses(average, kind, np.random.default_rng(0), n, 0.0, lam) for kind in ANCHOR_TYPES}
    thumb_path = anchor_configurations(hand, "thumb", BENDING, np.linspace(0.0, 1.0, 30), lam)
    steps = []
    for f, finger in enumerate(FINGERS):
        for kind in ANCHOR_TYPES:
            for k in range(n):
                q, t = targets[kind][0][f, k], float(targets[kind][1][f, k])
                title = f"{finger} {kind} {k + 1}/{n}"
                name = f"{finger}-{kind}-{k + 1}of{n}-lam{lam:g}"
                if finger == "thumb" and kind == BENDING:
                    path = image_dir / f"{hand.name}-{hand.urdf_hash[:8]}-{name}.png"
                    robot_q = anchor_configurations(hand, "thumb", BENDING, np.array([t]), lam)[0]
                    if render and not path.is_file():
                        render_robot_thumb(hand, robot_q, thumb_path, f"robot thumb bending {k + 1}/{n}", path)
                    words = _THUMB_BENDING
                else:
                    path = image_dir / f"human-{name}.png"
                    if render and not path.is_file():
                        render_human_pose(q, finger, title, path, average.skeleton)
                    words = _WORDS[kind]
                steps.append(
                    Step(
                        "anchor",
                        finger,
                        words.format(finger=finger, k=k + 1, n=n),
                        kind,
                        k,
                        t=t,
                        target=q,
                        image=path if render else None,
                    )
                )
    return steps


def captured_anchors(captures: list[tuple[Step, Window]], settings: CalibrationSettings) -> AnchorSet:
    """The P1 anchor set: per type, digit and pose, all five held fingertips and the pose's parameter t."""
    n = settings.anchor_count
    hand_tips = {kind: np.full((len(FINGERS), n, len(FINGERS), 3), np.nan) for kind in ANCHOR_TYPES}
    ts = {kind: np.full((len(FINGERS), n), np.nan) for kind in ANCHOR_TYPES}
    for step, window in captures:
        f = FINGERS.index(step.finger)
        hand_tips[step.anchor_kind][f, step.index] = window.mean_tips()
        ts[step.anchor_kind][f, step.index] = step.t
    missing = [
        f"{FINGERS[f]} {kind}" for kind in ANCHOR_TYPES for f in range(len(FINGERS)) if np.isnan(ts[kind][f]).any()
    ]
    if missing:
        raise CalibrationError(f"Anchor poses are missing for {', '.join(missing)}; run the calibration again.")
    anchors = AnchorSet(
        hand_tips, ts, {"k0": n, "bending_lambda": settings.anchor_lambda, "source": "lerobot-calibrate"}
    )
    check_spans(anchors)
    return anchors


def check_spans(anchors: AnchorSet) -> None:
    """Refuse anchors of a digit whose poses barely differ: they cannot say where that digit goes."""
    for kind in ANCHOR_TYPES:
        for f, tips in enumerate(anchors.tips(kind)):
            span = float(np.ptp(tips, axis=0).max())
            if span < MIN_ANCHOR_SPAN_M:
                raise CalibrationError(
                    f"The {FINGERS[f]}'s {kind} anchor poses span only {span * 1000:.1f} mm, so they cannot place "
                    "the finger; redo them, following the pictured poses."
                )
