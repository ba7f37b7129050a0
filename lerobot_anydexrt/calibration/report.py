"""The calibration report: what the calibration learned, shown so a user can judge it and act on it.

Written next to the calibration (`report/<hand>/report.md` with PNG figures and `report.json`):

- per finger, the operator's fingertip cloud, its mapping, and the robot's fingertip workspace, from two
  viewpoints (side: x-z, back of the hand: y-z): a collapsed or misplaced map is visible at a glance;
- the paired anchors (P2 human, P3 robot) with the mapped human anchors and their residuals;
- the contact classifier's ROC per thumb-finger pair on the held-out contact captures;
- GMC / LMC on the held-out exploration samples, mapper level and end to end (`metrics.motion`);
- pinches on the held-out contact captures: robot thumb-finger gap on captures labelled pinching, with
  the contact refinement on and off, and false closures on captures whose glove pair is > 3 cm apart;
- warnings a user can act on: a finger with few samples, anchors far from the mapping, a collapsed map,
  and a glove frame that looks rotated against the wrist-frame convention.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.captures import Captures, load_captures
from lerobot_anydexrt.frames import FINGERS, palm_normal_from_keypoints
from lerobot_anydexrt.hands.tables import sample_table
from lerobot_anydexrt.metrics import end_to_end, mapper_level, motion_consistency
from lerobot_anydexrt.retarget import Retargeter
from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE
from lerobot_anydexrt.retarget.normalization import bounding_box
from lerobot_anydexrt.retarget.robot_anchors import anchor_pairs

# Warn below this many training samples of a finger (the flow's default minimum).
RECOMMENDED_SAMPLES = 300
# Warn when a finger's mapped anchors are farther than this from their robot partners (median).
ANCHOR_WARN_M = 0.015
# Warn when the glove's palm normal or finger direction is this far from the convention's axis.
ROTATION_WARN_DEG = 30.0
# Warn when the mapped cloud spans less than this share of the robot workspace (a collapsed map).
COLLAPSE_RATIO = 0.3
# Held-out samples scored for GMC / LMC (the end-to-end level runs the solver on each).
MAX_SCORED = 400
_VIEWS = (("side (x palmar, z distal)", 2, 0), ("back of hand (y thumb side, z distal)", 2, 1))


@dataclass
class ReportData:
    """The numbers of a report (also written as `report.json`)."""

    hand: str
    samples_per_finger: dict[str, int]
    anchor_residual_mm: dict[str, float]
    extent_ratio: dict[str, float]
    roc_auc: dict[str, float]
    motion: dict[str, Any]
    frame_check_deg: dict[str, float]
    warnings: list[str] = field(default_factory=list)
    pinch: dict[str, Any] = field(default_factory=dict)


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _extent(points: np.ndarray) -> float:
    """Largest range of a cloud (N, 3) along its principal axes, the normalisation's own measure."""
    return float(bounding_box(points[:, None])[1].max()) if len(points) else 0.0


def frame_check(keypoints: np.ndarray) -> dict[str, float]:
    """Angles (degrees) between the glove's palm normal / finger direction and the convention's +x / +z."""
    normal = palm_normal_from_keypoints(keypoints).mean(0)
    distal = (keypoints[:, 9] - keypoints[:, 0]).mean(0)  # wrist -> middle knuckle

    def angle(v: np.ndarray, axis: np.ndarray) -> float:
        return float(np.degrees(np.arccos(np.clip(v @ axis / max(np.linalg.norm(v), 1e-12), -1.0, 1.0))))

    return {"palm_normal_vs_x": angle(normal, np.eye(3)[0]), "fingers_vs_z": angle(distal, np.eye(3)[2])}


def roc_curve(scores: np.ndarray, labels: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """False and true positive rates over all thresholds, and the area under the curve (nan if one class)."""
    labels = np.asarray(labels, bool)
    pos, neg = int(labels.sum()), int((~labels).sum())
    if pos == 0 or neg == 0:
        return np.array([0.0, 1.0]), np.array([0.0, 1.0]), float("nan")
    order = np.argsort(-np.asarray(scores), kind="stable")
    hits = labels[order]
    tpr = np.concatenate([[0.0], np.cumsum(hits) / pos])
    fpr = np.concatenate([[0.0], np.cumsum(~hits) / neg])
    return fpr, tpr, float(np.trapezoid(tpr, fpr))


def _scored(human, n: int) -> tuple[np.ndarray, np.ndarray]:
    idx = np.linspace(0, len(human) - 1, min(n, len(human))).astype(int)
    return human.fingertips[idx].astype(np.float64), human.frames[idx].astype(np.float64)


def _motion(
    retargeter: Retargeter, captures: Captures, robot_tips: np.ndarray, robot_frames: np.ndarray
) -> dict[str, Any]:
    tips, frames = _scored(captures.human_holdout, MAX_SCORED)
    mapper = motion_consistency(mapper_level(retargeter.map_fingertips, robot_tips, robot_frames), tips, frames)
    e2e = motion_consistency(end_to_end(retargeter.step_batch, retargeter.hand), tips, frames)
    return {"samples": len(tips), "mapper": mapper.summary(), "end_to_end": e2e.summary()}


def _pinch(retargeter: Retargeter, contact) -> dict[str, Any]:
    """Per pair and refinement setting: captures labelled pinching, robot success (< 1 cm) and median gap;
    false closures (robot pair < 1 cm) on captures whose glove pair is more than 3 cm apart."""
    from lerobot_anydexrt.metrics.pinch import ROBOT_SUCCESS_M

    tips = contact.fingertips.astype(np.float64)
    n_pairs = len(retargeter.hand.fingers) - 1
    labels = np.asarray(contact.labels)[:, :n_pairs].astype(bool)
    far = np.linalg.norm(tips[:, 1 : n_pairs + 1] - tips[:, :1], axis=-1) > 0.03
    out: dict[str, Any] = {}
    saved = retargeter.use_contact
    for setting, use in (("on", True), ("off", False)):
        retargeter.use_contact = use and saved
        robot = np.asarray(retargeter.hand.fingertips(retargeter.retarget_batch(tips)))
        gap = np.linalg.norm(robot[:, 1:] - robot[:, :1], axis=-1)
        out[setting] = {
            f"thumb-{retargeter.hand.fingers[p + 1]}": {
                "n": int(labels[:, p].sum()),
                "success": float((gap[labels[:, p], p] < ROBOT_SUCCESS_M).mean()) if labels[:, p].any() else None,
                "median_gap_mm": float(np.median(gap[labels[:, p], p]) * 1000) if labels[:, p].any() else None,
            }
            for p in range(n_pairs)
        }
        out[setting]["false_closure"] = float((gap[far] < ROBOT_SUCCESS_M).mean()) if far.any() else None
    retargeter.use_contact = saved
    return out


def _pinch_lines(pinch: dict[str, Any]) -> list[str]:
    if not pinch:
        return []

    def cell(p: dict[str, Any]) -> str:
        return "n/a" if p["success"] is None else f"{100 * p['success']:.0f} % / {p['median_gap_mm']:.1f} mm"

    def false(v: float | None) -> str:
        return "n/a" if v is None else f"{100 * v:.1f} %"

    pairs = [k for k in pinch["on"] if k != "false_closure"]
    return [
        "## Pinches (held-out contact captures)",
        "",
        "Robot thumb-finger success (gap < 1 cm) and median gap on captures labelled pinching, contact refinement "
        "on and off; false closures on captures whose glove pair is more than 3 cm apart.",
        "",
        "| pair | captures | refinement on | off |",
        "|---|---|---|---|",
        *[f"| {k} | {pinch['on'][k]['n']} | {cell(pinch['on'][k])} | {cell(pinch['off'][k])} |" for k in pairs],
        f"| false closures | | {false(pinch['on']['false_closure'])} | {false(pinch['off']['false_closure'])} |",
        "",
    ]


def _clouds_figure(
    path: Path, fingers: tuple[str, ...], human: np.ndarray, mapped: np.ndarray, robot: np.ndarray
) -> None:
    plt = _plt()
    fig, axes = plt.subplots(len(fingers), 2, figsize=(7.5, 2.6 * len(fingers)), dpi=80, squeeze=False)
    for f, finger in enumerate(fingers):
        for col, (title, u, v) in enumerate(_VIEWS):
            ax = axes[f, col]
            ax.scatter(robot[:, f, u], robot[:, f, v], s=1, c="0.75", label="robot workspace")
            ax.scatter(human[:, f, u], human[:, f, v], s=2, c="tab:blue", alpha=0.5, label="human")
            ax.scatter(mapped[:, f, u], mapped[:, f, v], s=2, c="tab:red", alpha=0.5, label="mapped")
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            ax.set_title(f"{finger}: {title}", fontsize=8)
    axes[0, 0].legend(fontsize=6, markerscale=4, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _anchors_figure(
    path: Path, fingers: tuple[str, ...], pairs: list[tuple[np.ndarray, np.ndarray]], mapped: list[np.ndarray]
) -> None:
    plt = _plt()
    fig, axes = plt.subplots(len(fingers), 2, figsize=(7.5, 2.6 * len(fingers)), dpi=80, squeeze=False)
    for f, finger in enumerate(fingers):
        human, robot = pairs[f]
        for col, (title, u, v) in enumerate(_VIEWS):
            ax = axes[f, col]
            ax.scatter(human[:, u], human[:, v], s=4, c="tab:blue", label="human anchors")
            ax.scatter(robot[:, u], robot[:, v], s=4, c="0.3", label="robot anchors")
            ax.scatter(mapped[f][:, u], mapped[f][:, v], s=4, c="tab:red", label="mapped human anchors")
            segments = np.stack([mapped[f], robot], axis=1)
            for seg in segments[:: max(1, len(segments) // 25)]:
                ax.plot(seg[:, u], seg[:, v], "-", c="tab:red", lw=0.5, alpha=0.6)
            ax.set_aspect("equal")
            ax.tick_params(labelsize=6)
            ax.set_title(f"{finger}: {title}", fontsize=8)
    axes[0, 0].legend(fontsize=6, loc="best")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _roc_figure(path: Path, curves: dict[str, tuple[np.ndarray, np.ndarray, float]]) -> None:
    plt = _plt()
    fig, ax = plt.subplots(figsize=(4.2, 4.0), dpi=80)
    for pair, (fpr, tpr, auc) in curves.items():
        ax.plot(fpr, tpr, label=f"{pair} (AUC {auc:.2f})")
    ax.plot([0, 1], [0, 1], ":", c="0.5")
    ax.set_xlabel("false positive rate", fontsize=8)
    ax.set_ylabel("true positive rate", fontsize=8)
    ax.set_title("contact classifier, held-out captures", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _warnings(data: ReportData, recommended: int) -> list[str]:
    out = []
    for finger, n in data.samples_per_finger.items():
        if n < recommended:
            out.append(
                f"The {finger} has only {n} exploration samples (recommended {recommended}); recalibrate and move "
                "it more widely."
            )
    for finger, mm in data.anchor_residual_mm.items():
        if mm > ANCHOR_WARN_M * 1000:
            out.append(
                f"The {finger}'s anchors end {mm:.0f} mm from their robot partners after mapping; redo its anchor "
                "poses more carefully, or train longer."
            )
    for finger, ratio in data.extent_ratio.items():
        if ratio < COLLAPSE_RATIO:
            out.append(
                f"The {finger}'s mapped motion spans only {ratio:.0%} of the robot finger's workspace (a collapsed "
                "map); train longer."
            )
    for name, angle in data.frame_check_deg.items():
        if angle > ROTATION_WARN_DEG:
            axis = "palm normal (+x)" if name.startswith("palm") else "finger direction (+z)"
            out.append(
                f"The glove's {axis} is {angle:.0f} degrees off the wrist-frame convention; the glove frame looks "
                "rotated: check the SDK client's axes (the retargeter tolerates it, but other tools may not)."
            )
    return out


def _markdown(data: ReportData, files: dict[str, str]) -> str:
    motion = data.motion
    lines = [
        f"# AnyDexRT calibration report: {data.hand}",
        "",
        "## Warnings",
        "",
        *([f"- {w}" for w in data.warnings] or ["- none"]),
        "",
        "## Fingertip clouds",
        "",
        "Blue: the operator's exploration; red: its mapping; grey: the robot fingertip workspace.",
        "",
        f"![clouds]({files['clouds']})",
        "",
        "| finger | samples | anchor residual (mm) | mapped / robot extent |",
        "|---|---|---|---|",
        *[
            f"| {f} | {data.samples_per_finger.get(f, 0)} | {data.anchor_residual_mm.get(f, float('nan')):.1f} | "
            f"{data.extent_ratio.get(f, float('nan')):.2f} |"
            for f in data.extent_ratio
        ],
        "",
        "## Anchors",
        "",
        "Human anchors (P2) in blue, robot anchors (P3) in grey, mapped human anchors in red, joined to their "
        "partners.",
        "",
        f"![anchors]({files['anchors']})",
        "",
        "## Contact classifier (held-out captures)",
        "",
        f"![roc]({files['roc']})",
        "",
        "| pair | AUC |",
        "|---|---|",
        *[f"| {pair} | {auc:.3f} |" for pair, auc in data.roc_auc.items()],
        "",
        f"## Motion consistency (held-out exploration, {motion['samples']} samples, eps 5 mm)",
        "",
        "| level | GMC | LMC |",
        "|---|---|---|",
        f"| mapper | {motion['mapper']['gmc']:.1f} | {motion['mapper']['lmc']:.1f} |",
        f"| end to end | {motion['end_to_end']['gmc']:.1f} | {motion['end_to_end']['lmc']:.1f} |",
        "",
        *_pinch_lines(data.pinch),
        "## Glove frame check",
        "",
        *[f"- {name}: {angle:.1f} degrees" for name, angle in data.frame_check_deg.items()],
        "",
        "Regenerate with `anydexrt report DIR`.",
        "",
    ]
    return "\n".join(lines)


def write_report(
    folder: str | Path, hand_ref: str, retargeter: Retargeter | None = None, captures: Captures | None = None
) -> Path:
    """Write `report/<hand>/report.md` (+ figures, `report.json`) for the hand's retargeter; returns its path."""
    folder = Path(folder)
    captures = captures or load_captures(folder)
    retargeter = retargeter or Retargeter.load(store.artifact_dir(folder, hand_ref))
    hand = retargeter.hand
    fingers = tuple(hand.fingers)
    out = folder / store.REPORT_DIR / Path(hand_ref).stem
    out.mkdir(parents=True, exist_ok=True)

    table = sample_table(hand, sampler=retargeter.table.sampler, n=retargeter.table.n, seed=retargeter.table.seed)
    robot = table.tips[np.linspace(0, len(table.tips) - 1, min(3000, len(table.tips))).astype(int)]
    human = captures.human.fingertips.astype(np.float64)
    mapped = retargeter.map_fingertips(human)
    pairs = list(zip(*anchor_pairs(hand, captures.anchors)))
    mapped_anchors = [retargeter.map_fingertips(_one_finger(h, f))[:, f] for f, (h, _) in enumerate(pairs)]
    residual = {
        fingers[f]: float(np.median(np.linalg.norm(m - r, axis=-1)) * 1000)
        for f, (m, (_, r)) in enumerate(zip(mapped_anchors, pairs))
    }

    contact = captures.contact_holdout
    scores = retargeter.contact(contact.fingertips.astype(np.float64))
    curves = {f"thumb-{fingers[p + 1]}": roc_curve(scores[:, p], contact.labels[:, p]) for p in range(len(fingers) - 1)}

    samples = captures.human.meta.get("samples_per_finger") or {}
    data = ReportData(
        hand=hand.name,
        samples_per_finger={f: int(samples.get(f, 0)) for f in FINGERS},
        anchor_residual_mm=residual,
        extent_ratio={
            fingers[f]: _extent(mapped[:, f]) / max(_extent(table.tips[:, f]), 1e-9) for f in range(len(fingers))
        },
        roc_auc={pair: auc for pair, (_, _, auc) in curves.items()},
        motion=_motion(retargeter, captures, table.tips, table.frames),
        frame_check_deg=frame_check(captures.human.keypoints.astype(np.float64)),
        pinch=_pinch(retargeter, contact) if retargeter.classifier else {},
    )
    data.warnings = _warnings(data, RECOMMENDED_SAMPLES)
    files = {"clouds": "clouds.png", "anchors": "anchors.png", "roc": "contact_roc.png"}
    _clouds_figure(
        out / files["clouds"],
        fingers,
        human[:: max(1, len(human) // 3000)],
        mapped[:: max(1, len(mapped) // 3000)],
        robot,
    )
    _anchors_figure(out / files["anchors"], fingers, pairs, mapped_anchors)
    _roc_figure(out / files["roc"], curves)
    (out / "report.json").write_text(json.dumps(vars(data), indent=2, default=float))
    path = out / "report.md"
    path.write_text(_markdown(data, files))
    return path


def _one_finger(tips: np.ndarray, finger: int) -> np.ndarray:
    """Human anchors (K, 3) of one finger as full hands (K, 5, 3) for the mapper (other fingers unused)."""
    hands = np.zeros((len(tips), len(FINGERS), 3))
    hands[:, finger] = tips
    return hands


def write_reports(name_or_path: str | Path, hand: str | None = None) -> list[Path]:
    """Regenerate the report of every retargeter in a calibration (or of `hand` only); returns the pages."""

    folder = store.resolve_folder(name_or_path)
    store.read_meta(folder)
    hands = sorted(p.name for p in folder.iterdir() if (p / MANIFEST_FILE).is_file())
    if hand is not None:
        if Path(hand).stem not in hands:
            raise store.CalibrationError(
                f"The calibration {folder} has no retargeter for {hand!r} (it has: {', '.join(hands) or 'none'})."
            )
        hands = [Path(hand).stem]
    if not hands:
        raise store.CalibrationError(
            f"The calibration {folder} holds no trained retargeter; re-train with `anydexrt train --from-calibration`."
        )
    return [write_report(folder, h) for h in hands]
