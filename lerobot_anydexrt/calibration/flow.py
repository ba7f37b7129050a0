"""The guided calibration: explore, anchors, contact captures, then P2 / P3, training, storage and report.

One `run_calibration` call drives a glove source and a prompter through every step (see `plan`), then
writes the result in one staged replacement of the id's calibration folder (`store.staged_folder`): the
captured samples, anchors and contact data, the retargeter trained on them for the robot hand, and the
report. Nothing touches an existing calibration until everything has succeeded, so an abort (`q`), a
Ctrl-C, a glove fault or a training error leaves the previous calibration exactly as it was.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from lerobot_anydexrt.calibration import anchors as anchor_steps
from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.capture import CaptureRejected, Clock, Sleep, Window, capture_still
from lerobot_anydexrt.calibration.captures import Captures, save_captures
from lerobot_anydexrt.calibration.explore import explore_finger
from lerobot_anydexrt.calibration.prompter import CONTACT_KINDS, Answer, CalibrationAborted, Prompter, Step
from lerobot_anydexrt.calibration.report import write_report
from lerobot_anydexrt.calibration.retrain import train_from_captures
from lerobot_anydexrt.calibration.settings import CalibrationSettings
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.human.data import PINCH_PAIRS, HumanData
from lerobot_anydexrt.settings import cache_dir
from lerobot_anydexrt.teleoperators.anydexrt_manus.glove.base import GloveSource

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel


def plan(hand: HandModel, settings: CalibrationSettings, image_dir: Path, render: bool = True) -> list[Step]:
    """Every step of a session, in order: explore each digit, anchors per digit, then contact captures."""
    steps = [
        Step("explore", f, f"Move your {f} through its whole range, slowly: bend it, stretch it, sweep it sideways.")
        for f in FINGERS
    ]
    steps += anchor_steps.anchor_prompts(hand, settings, image_dir, render)
    for repeat in range(settings.contact_repeats):
        steps += [
            Step("pinch", f, f"Pinch: press your thumb pad firmly onto your {f} pad and hold.", repeat=repeat)
            for f in FINGERS[1:]
        ]
        steps.append(
            Step(
                "near",
                None,
                "Bring your thumb close to one fingertip (1.5-3 cm) without touching, and hold.",
                repeat=repeat,
            )
        )
        steps.append(Step("open", None, "Open your hand, fingers apart and relaxed, and hold.", repeat=repeat))
    return steps


def _capture(step: Step, source: GloveSource, clock: Clock, sleep: Sleep, settings: CalibrationSettings) -> Window:
    """One step's window; the local frames of the training data need the glove's 21 keypoints."""
    if step.kind == "explore":
        window = explore_finger(
            source, FINGERS.index(step.finger), clock, sleep, settings.explore(), settings.capture(), settings.progress
        )
    else:
        window = capture_still(source, clock, sleep, settings.capture())
    if window.keypoints is None:
        raise CaptureRejected(
            "invalid",
            "The glove sends fingertips only; calibration needs its 21 hand keypoints (set the SDK client to send "
            "keypoints).",
        )
    return window


def collect(
    steps: list[Step],
    source: GloveSource,
    prompter: Prompter,
    clock: Clock,
    sleep: Sleep,
    settings: CalibrationSettings,
) -> list[Window]:
    """Run the prompts: Enter captures, r goes back one step, q aborts; refused captures are asked again."""
    windows: list[Window | None] = [None] * len(steps)
    i = 0
    while i < len(steps):
        step = steps[i]
        answer = prompter.ask(step, i, len(steps))
        if answer is Answer.ABORT:
            raise CalibrationAborted("Calibration aborted; the previous calibration, if any, is unchanged.")
        if answer is Answer.REDO:
            i = max(i - 1, 0)
            continue
        try:
            windows[i] = _capture(step, source, clock, sleep, settings)
        except CaptureRejected as exc:
            prompter.rejected(step, str(exc))
            continue
        i += 1
    return [w for w in windows if w is not None]


def _human(windows: list[Window], meta: dict[str, Any], labels: np.ndarray | None = None) -> HumanData:
    keypoints = np.concatenate([w.keypoints for w in windows])
    return HumanData.from_keypoints(keypoints, labels=labels, meta=meta)


def _contact_label(step: Step) -> np.ndarray:
    label = np.zeros(len(PINCH_PAIRS), dtype=bool)
    if step.kind == "pinch":
        label[FINGERS.index(step.finger) - 1] = True
    return label


def assemble(steps: list[Step], windows: list[Window], settings: CalibrationSettings, meta: dict[str, Any]) -> Captures:
    """Turn the accepted windows into training data, held-out data and anchors."""
    explore = [(s, w) for s, w in zip(steps, windows) if s.kind == "explore"]
    cut = [int(round(len(w.fingertips) * (1.0 - settings.holdout_fraction))) for _, w in explore]
    train = [Window(w.fingertips[:c], w.keypoints[:c]) for (_, w), c in zip(explore, cut)]
    held = [Window(w.fingertips[c:], w.keypoints[c:]) for (_, w), c in zip(explore, cut)]
    per_finger = {s.finger: len(w.fingertips) for s, w in explore}  # explored, before the hold-out split
    human = _human(train, {**meta, "part": "exploration", "samples_per_finger": per_finger})
    human_holdout = _human(held, {**meta, "part": "exploration, held out"})

    contact = [(s, w) for s, w in zip(steps, windows) if s.kind in CONTACT_KINDS]
    last = settings.contact_repeats - 1
    parts = {}
    for name, keep in (("train", lambda s: s.repeat < last), ("holdout", lambda s: s.repeat == last)):
        chosen = [(s, w) for s, w in contact if keep(s)]
        labels = np.concatenate([np.repeat(_contact_label(s)[None], len(w.fingertips), 0) for s, w in chosen])
        parts[name] = _human([w for _, w in chosen], {**meta, "part": f"contact captures ({name})"}, labels)
    anchors = anchor_steps.captured_anchors([(s, w) for s, w in zip(steps, windows) if s.kind == "anchor"], settings)
    return Captures(human, human_holdout, anchors, parts["train"], parts["holdout"])


def run_calibration(
    source: GloveSource,
    prompter: Prompter,
    hand: HandModel,
    hand_ref: str,
    folder: Path,
    settings: CalibrationSettings,
    clock: Clock,
    sleep: Sleep,
    meta: dict[str, Any] | None = None,
    log: Callable[[str], None] = print,
    render_targets: bool = True,
) -> Path:
    """The whole session; returns the calibration folder, replaced only once everything succeeded.

    `hand_ref` is how the teleoperator names the hand (`--teleop.hand`: a built-in name or a spec path);
    the artifact is stored under it, where the teleoperator looks. `render_targets=False` skips the
    target-pose pictures (nobody looks at them in a headless session).
    """
    meta = {"hand": hand.name, **(meta or {})}
    steps = plan(hand, settings, cache_dir() / "calibration-targets", render_targets)
    prompter.info(f"AnyDexRT calibration: {len(steps)} steps (5 explorations, anchors, contact captures).")
    windows = collect(steps, source, prompter, clock, sleep, settings)
    captures = assemble(steps, windows, settings, meta)
    with store.staged_folder(folder) as staging:
        save_captures(staging, captures)
        log("training the retargeter ...")
        retargeter = train_from_captures(hand, captures, settings)
        retargeter.save(store.artifact_dir(staging, hand_ref))
        store.write_meta(staging, {**meta, "settings": vars(settings).copy()})
        report = write_report(staging, hand_ref, retargeter, captures) if settings.report else None
    if report is not None:
        log(f"calibration report: {folder / report.relative_to(staging)}")
    log(f"calibration saved: {folder}")
    return folder
