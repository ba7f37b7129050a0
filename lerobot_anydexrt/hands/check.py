"""`hands check`: does a hand spec load, and does its hand follow the shared frame convention?

Loading already verifies the files and links (it raises HandSpecError otherwise). The convention
checks look at the neutral pose and at where the fingers go when they move: fingertips toward +z,
index at larger y than the last finger, thumb on the +y side, and fingers curling toward +x (the palm
normal). A hand that fails needs a `base_rotation` (or a different root link) in its spec.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.hands.model import HandModel
from lerobot_anydexrt.hands.samplers import sample_joints

# A finger "points toward +z" when its distal direction is within this angle of +z at neutral.
MAX_TILT_DEG = 45.0
CHECK_SAMPLES = 1000


@dataclass(frozen=True)
class Check:
    name: str
    passed: bool
    detail: str


@dataclass(frozen=True)
class HandReport:
    hand: HandModel
    checks: tuple[Check, ...]

    @property
    def ok(self) -> bool:
        return all(c.passed for c in self.checks)

    def format(self) -> str:
        """What was found and whether each check passed, for the terminal."""
        hand = self.hand
        names = lambda idx: ", ".join(hand.joint_names[i] for i in idx) or "-"  # noqa: E731
        lines = [
            f"hand {hand.name}: {hand.dof} actuated joints, fingers {', '.join(hand.fingers)}, {hand.spec.side} hand",
            f"  spec {hand.spec.source}" if hand.spec.source else f"  spec (in memory) {hand.name}",
            f"  urdf {hand.spec.urdf} (sha256 {hand.urdf_hash[:12]}, a {hand.spec.urdf_side} hand"
            + (", mirrored)" if hand.spec.mirrors_urdf else ")"),
            f"  root link {hand.spec.root_link}, base rotation rpy {list(hand.spec.base_rotation)}",
        ]
        if hand.fixed_joints:
            lines.append("  fixed joints " + ", ".join(f"{k}={v:g}" for k, v in hand.fixed_joints.items()))
        tips = hand.fingertips(hand.neutral_q())
        for f, finger in enumerate(hand.fingers):
            roles = hand.roles[finger]
            flexion = (
                ", ".join(
                    f"{hand.joint_names[j]}{'+' if s > 0 else '-'}" for j, s in zip(roles.flexion, roles.flexion_sign)
                )
                or "-"
            )
            coupling = "-"
            if roles.coupling is not None:
                pip, dip, ratio = roles.coupling
                coupling = f"{hand.joint_names[dip]} = {ratio:.3g} x {hand.joint_names[pip]}"
            limit = (
                ""
                if roles.abduction_limit is None or not roles.abduction
                else f" (human-like within +-{np.degrees(roles.abduction_limit):.0f} deg)"
            )
            last, prev = hand.frame_joints[finger]
            lines += [
                f"  {finger}: tip link {hand.spec.fingers[finger].tip_link} at "
                f"{np.round(tips[f] * 1000, 1).tolist()} mm (neutral)",
                f"      joints {names(hand.finger_joints[finger])}",
                f"      flexion {flexion} | abduction {names(roles.abduction)}{limit} | DIP coupling {coupling}",
                f"      frame from last joint {last} and previous {prev}",
            ]
        lines += [f"  [{'ok' if c.passed else 'FAIL'}] {c.name}: {c.detail}" for c in self.checks]
        return "\n".join(lines)


def check_hand(hand: HandModel, seed: int = 0) -> HandReport:
    """Run the frame-convention checks on a loaded hand."""
    q0 = hand.neutral_q()
    tips, frames = hand.forward(q0)
    others = [f for f, name in enumerate(hand.fingers) if name != "thumb"]
    thumb = hand.fingers.index("thumb")
    middle = hand.fingers.index("middle")

    tilt = np.degrees(np.arccos(np.clip(frames[others, 2, 0], -1.0, 1.0)))  # angle of e1 to +z
    toward_z = Check(
        "fingertips toward +z at neutral",
        bool(np.all(tilt <= MAX_TILT_DEG)),
        ", ".join(f"{hand.fingers[f]} {t:.0f} deg from +z" for f, t in zip(others, tilt)),
    )
    index_y, last_y = tips[hand.fingers.index("index"), 1], tips[-1, 1]
    order_y = Check(
        f"index at larger y than {hand.fingers[-1]}",
        bool(index_y > last_y),
        f"index y {index_y * 1000:.1f} mm, {hand.fingers[-1]} y {last_y * 1000:.1f} mm",
    )
    thumb_side = Check(
        "thumb on the +y side",
        bool(tips[thumb, 1] > tips[middle, 1]),
        f"thumb y {tips[thumb, 1] * 1000:.1f} mm, middle y {tips[middle, 1] * 1000:.1f} mm",
    )
    moved = hand.fingertips(sample_joints(hand, "uniform", CHECK_SAMPLES, seed)).mean(axis=0) - tips  # (F, 3)
    palmar = (moved[others, 0] > 0) & (moved[others, 0] > np.abs(moved[others, 1]))
    palm = Check(
        "palm normal +x (fingers curl toward +x)",
        bool(np.all(palmar)),
        ", ".join(f"{hand.fingers[f]} {moved[f, 0] * 1000:+.0f} mm" for f in others)
        + " mean x travel over the joint range",
    )
    flexing = Check(
        "every finger has a flexion joint",
        all(len(hand.roles[f].flexion) > 0 for f in hand.fingers),
        ", ".join(f"{f} {len(hand.roles[f].flexion)}" for f in hand.fingers),
    )
    return HandReport(hand, (toward_z, order_y, thumb_side, palm, flexing))
