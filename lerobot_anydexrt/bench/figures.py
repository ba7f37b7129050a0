"""The benchmark's PNG figures, drawn from the summary and the cached results (matplotlib, no display).

- calibration sensitivity: end-to-end LMC (solid) and mapper LMC (dashed) of each method against the
  misalignment angle, one panel per rotation axis;
- stability: the seed spread of the retargeted fingertip positions per hand and stochastic method (log
  scale, since the paper's claim is an order of magnitude);
- fingertip clouds per hand: for each robot finger, the held-out human tips, AnyDexRT's mapped tips and
  the robot tips it commands, over the robot's reachable workspace, in the side view (x: palm normal,
  z: wrist to middle finger) where flexion shows.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.bench.methods import METHODS


def _pyplot() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def calibration_figure(calibration: dict[str, Any], hand: str, path: Path) -> Path:
    plt = _pyplot()
    axes_names = list(calibration)
    fig, axes = plt.subplots(1, len(axes_names), figsize=(4.2 * len(axes_names), 3.4), squeeze=False, sharey=True)
    for ax, axis in zip(axes[0], axes_names):
        for i, (m, levels) in enumerate(calibration[axis].items()):
            color = f"C{i}"
            for level, style in (("end_to_end", "-o"), ("mapper", "--x")):
                points = [(float(d), v) for d, v in levels[level].items() if v is not None]
                if points:
                    d, v = zip(*sorted(points))
                    label = METHODS[m].label + ("" if level == "end_to_end" else " (mapper)")
                    ax.plot(d, v, style, color=color, label=label, markersize=4)
        ax.set_title(f"{hand}: rotation about {axis}")
        ax.set_xlabel("misalignment (degrees)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("LMC (%)")
    if axes[0][-1].get_legend_handles_labels()[0]:  # nothing drawn yet in a partial run
        axes[0][-1].legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def stability_figure(table1: dict[str, Any], path: Path) -> Path:
    plt = _pyplot()
    hands = list(table1)
    methods = [m for m in next(iter(table1.values())) if METHODS[m].stochastic]
    fig, ax = plt.subplots(figsize=(1.1 * len(hands) + 2.5, 3.4))
    width = 0.8 / max(len(methods), 1)
    spread = [table1[h][m]["stability_mm"] for h in hands for m in methods]
    for i, m in enumerate(methods):
        values = [table1[h][m]["stability_mm"] for h in hands]
        x = np.arange(len(hands)) + (i - (len(methods) - 1) / 2) * width
        ax.bar(x, [np.nan if v is None else v for v in values], width, label=METHODS[m].label, color=f"C{i}")
    ax.set_xticks(np.arange(len(hands)), hands)
    if any(v is not None and v > 0 for v in spread):  # none yet in a partial run with one seed done
        ax.set_yscale("log")
    ax.set_ylabel("seed spread of retargeted tips (mm)")
    ax.set_title("Stability over training seeds (deterministic methods: 0)")
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def cloud_figure(hand: Any, clouds: dict[str, list], workspace: np.ndarray, path: Path) -> Path:
    """Side view per finger: workspace (light grey), human (grey), mapped (blue), robot (orange) tips."""
    plt = _pyplot()
    fingers = hand.fingers
    fig, axes = plt.subplots(1, len(fingers), figsize=(2.9 * len(fingers), 3.2), squeeze=False)
    layers = (
        ("human", "0.45", "human (held-out operators)"),
        ("mapped", "C0", "AnyDexRT mapped"),
        ("robot", "C1", "robot (solved)"),
    )
    for j, (ax, finger) in enumerate(zip(axes[0], fingers)):
        ax.scatter(workspace[:, j, 0], workspace[:, j, 2], s=1, color="0.88", label="robot workspace")
        for key, color, label in layers:
            if key in clouds:
                pts = np.asarray(clouds[key])[:, j]
                ax.scatter(pts[:, 0], pts[:, 2], s=4, color=color, label=label, alpha=0.7)
        ax.set_title(finger)
        ax.set_xlabel("x palm normal (m)")
        ax.set_aspect("equal", adjustable="datalim")
    axes[0][0].set_ylabel("z toward the fingers (m)")
    axes[0][-1].legend(fontsize=6, loc="best", markerscale=3)
    fig.suptitle(f"{hand.name}: fingertip clouds (AnyDexRT, seed 0)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
