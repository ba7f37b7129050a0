"""Pictures of the pose an operator is asked to imitate during anchor collection.

Words ("bend the index with the two outer joints at half the knuckle angle") are hard to follow;
a picture is not. A human target is drawn on the average hand skeleton from two viewpoints: from the
side (palm normal x against the distal axis z: bending shows) and from the back of the hand (y against
z: lateral rotation shows), with the target digit highlighted. The thumb's bending anchors imitate the
robot thumb (the paper's appendix D), so those are drawn from the robot hand: its fingertips, the thumb's
bending trajectory, and the target tip with its distal direction.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.skeleton import HandSkeleton

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

_VIEWS = (
    ("side: bending", 2, 0, "z distal (m)", "x palmar (m)"),
    ("back of hand: lateral", 2, 1, "z distal (m)", "y thumb side (m)"),
)
_HIGHLIGHT, _OTHER = "tab:red", "0.65"


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(7.0, 3.4), dpi=90)
    return plt, fig, axes


def render_human_pose(
    q: np.ndarray, finger: str, title: str, path: str | Path, skeleton: HandSkeleton | None = None
) -> Path:
    """A PNG of the skeleton in pose q (5, 4) with `finger` highlighted; returns its path."""
    skeleton = skeleton or HandSkeleton.from_anthropometry()
    kp = skeleton.forward(q)
    highlight = FINGERS.index(finger)
    plt, fig, axes = _figure()
    for ax, (name, u, v, xlabel, ylabel) in zip(axes, _VIEWS):
        for d in range(len(FINGERS)):
            chain = kp[[0, *range(4 * d + 1, 4 * d + 5)]]
            style = {"color": _HIGHLIGHT, "lw": 3.0, "zorder": 3} if d == highlight else {"color": _OTHER, "lw": 1.5}
            ax.plot(chain[:, u], chain[:, v], "-o", ms=3, **style)
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    fig.suptitle(title, fontsize=10)
    return _save(plt, fig, path)


def render_robot_thumb(hand: HandModel, q: np.ndarray, trajectory_q: np.ndarray, title: str, path: str | Path) -> Path:
    """A PNG of the robot hand's fingertips at q (D,), the thumb's bending trajectory (K, D) and the target."""
    tips, frames = hand.forward(np.asarray(q, dtype=np.float64))
    path_tips = hand.fingertips(np.asarray(trajectory_q, dtype=np.float64))[:, 0]
    thumb, distal = tips[0], frames[0][:, 0]
    segment = np.stack([thumb - 0.03 * distal, thumb])
    plt, fig, axes = _figure()
    for ax, (name, u, v, xlabel, ylabel) in zip(axes, _VIEWS):
        ax.plot(path_tips[:, u], path_tips[:, v], "--", color=_OTHER, lw=1.2, label="thumb bending path")
        ax.scatter(tips[1:, u], tips[1:, v], color=_OTHER, s=18, label="other fingertips")
        ax.plot(segment[:, u], segment[:, v], "-", color=_HIGHLIGHT, lw=3.0)
        ax.scatter([thumb[u]], [thumb[v]], color=_HIGHLIGHT, s=40, zorder=3, label="target thumb tip")
        ax.scatter([0.0], [0.0], marker="x", color="k", s=25, label="wrist")
        ax.set_title(name, fontsize=9)
        ax.set_xlabel(xlabel, fontsize=8)
        ax.set_ylabel(ylabel, fontsize=8)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    axes[0].legend(fontsize=6, loc="best")
    fig.suptitle(title, fontsize=10)
    return _save(plt, fig, path)


def _save(plt, fig, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
