"""The data of the simulation study: one training operator, held-out operators, and a real recording.

Training (what a learning method may see): simulated operator 0 of population 0 wears the `manus`
simulated glove for a free-motion recording (synergies, single-digit sweeps, uniform poses), performs
the paper's anchors through the same glove session, and gives labelled pinch / non-pinch poses for the
contact classifier. Evaluation never uses that operator: held-out operators 5, 6, ... of the same
population have other hand sizes, joint ranges and glove sessions, and record a continuous trajectory
(scored by GMC / LMC and coverage) and a labelled pinch set (scored on the *true* pinch frames, the
glove measurement being what the retargeters see). Each test operator's hand is scaled about the wrist
to the training hand's palm length (`size_matched`, what `Retargeter.set_operator` does at run time),
for every method alike: all of them see the same frames.

A frame misalignment (calibration sensitivity) rotates everything a method reads - training recording,
anchors, contact poses and test inputs - about one wrist axis, as a glove mounted askew would.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from lerobot_anydexrt.human.anchors import AnchorSet, human_anchors
from lerobot_anydexrt.human.data import HumanData, load_human, rotate, scaled
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.human.operator import SimulatedOperator, operators
from lerobot_anydexrt.human.pinch import pinch_set
from lerobot_anydexrt.human.recording import record
from lerobot_anydexrt.retarget.simulated_guidance import approximate_human_anchors, simulated_free_motion

TRAINING_OPERATOR = 0
FIRST_HELD_OUT = 5
# Share of a real recording used for training; the rest (later frames) is the test.
REAL_TRAIN_SHARE = 0.8
# Length of each held-out operator's trajectory (10 s at 120 Hz): the scored frames are spread over it,
# since a few hundred consecutive glove frames are nearly one pose.
TRAJECTORY_FRAMES = 1200


@dataclass(frozen=True)
class TrainingSet:
    """What a learning method trains on: a recording, the operator's anchors and labelled contact poses."""

    human: HumanData
    anchors: AnchorSet
    contact: HumanData | None  # None: the trainer falls back to the simulated operator's poses

    def rotated(self, rotation: Rotation) -> TrainingSet:
        contact = None if self.contact is None else rotate(self.contact, rotation)
        return TrainingSet(rotate(self.human, rotation), self.anchors.rotated(rotation), contact)


@dataclass(frozen=True)
class TestSet:
    """One evaluation operator: `motion` frames scored by GMC / LMC, `pinch` / `pinch_true` for pinch success.

    `motion` is spread evenly over the recording `trajectory` (T, 5, 3), whose consecutive frames are
    what a teleoperation loop sees (latency is timed on them). `pinch` is what the glove measured (the
    retargeter's input) and `pinch_true` the true fingertips of the same poses (which decide whether the
    human pinches); both (P, 5, 3).
    """

    name: str
    hand_scale: float
    motion: HumanData
    trajectory: np.ndarray
    pinch: np.ndarray
    pinch_true: np.ndarray
    size_factor: float = 1.0  # how much `size_matched` scaled this operator's hand

    def scaled(self, factor: float) -> TestSet:
        return replace(
            self,
            motion=scaled(self.motion, factor),
            trajectory=self.trajectory * factor,
            pinch=self.pinch * factor,
            pinch_true=self.pinch_true * factor,
            size_factor=self.size_factor * factor,
        )

    def rotated(self, rotation: Rotation) -> TestSet:
        m = rotation.as_matrix().T
        return replace(
            self,
            motion=rotate(self.motion, rotation),
            trajectory=self.trajectory @ m,
            pinch=self.pinch @ m,
            pinch_true=self.pinch_true @ m,
        )


def misalignment(axis: str, degrees: float) -> Rotation:
    """The rotation of a glove frame misaligned by `degrees` about wrist axis `axis` ("x", "y" or "z")."""
    return Rotation.from_euler(axis, degrees, degrees=True)


def training_set(frames: int, contact_poses: int) -> TrainingSet:
    """Operator 0's glove recording, anchors (through the same glove) and labelled contact poses."""
    op = SimulatedOperator.create(TRAINING_OPERATOR)
    glove = SimulatedGlove(op, seed=0)
    human = simulated_free_motion(op, glove, frames, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    anchors = human_anchors(op, rng, measure=glove.keypoints)
    q, _ = pinch_set(op, contact_poses, rng)
    return TrainingSet(human, anchors, glove.measure(q, held=True).measured)


def held_out_sets(n_operators: int, motion_frames: int, pinch_frames: int) -> list[TestSet]:
    """`n_operators` held-out operators, each with a trajectory recording (`motion_frames` of it scored) and a
    labelled pinch set."""
    out = []
    for op in operators(n_operators, seed=0, start=FIRST_HELD_OUT):
        trajectory = record(op, max(TRAJECTORY_FRAMES, motion_frames), sampler="trajectory", seed=op.index).measured
        motion = trajectory.select(np.linspace(0, len(trajectory) - 1, motion_frames).round().astype(int))
        pinch = record(op, pinch_frames, sampler="pinch", seed=op.index)
        out.append(
            TestSet(
                f"operator {op.index}",
                op.scale,
                motion,
                trajectory.fingertips,
                pinch.measured.fingertips,
                pinch.true.fingertips,
            )
        )
    return out


def size_matched(tests: list[TestSet], train: TrainingSet) -> list[TestSet]:
    """Each test operator's hand scaled to the training hand's palm length (unchanged without keypoints)."""
    if train.human.keypoints is None:
        return tests
    reference = operator_palm_length(train.human.keypoints)
    return [
        t if t.motion.keypoints is None else t.scaled(reference / operator_palm_length(t.motion.keypoints))
        for t in tests
    ]


def real_data(path: str | Path) -> tuple[TrainingSet, TestSet]:
    """A real recording split in time: the first 80 % trains, the rest tests.

    It has neither anchors nor contact labels, so the anchors are the simulated operator's carried into
    its space (what `anydexrt train` does without `--anchors`) and the trainer supplies contact poses.
    Its pinch frames are judged on the recording itself (no ground truth beyond the tracker).
    """
    human = load_human(path)
    cut = int(round(REAL_TRAIN_SHARE * len(human)))
    train, test = human.select(slice(0, cut)), human.select(slice(cut, None))
    tips = np.asarray(test.fingertips, np.float64)
    training = TrainingSet(train, approximate_human_anchors(train), None)
    return training, size_matched([TestSet(Path(path).name, float("nan"), test, tips, tips, tips)], training)[0]
