"""What the built-in simulated operator supplies when a user gives no anchors or no contact labels.

Both fallbacks let the simulated operator perform the missing poses through the simulated glove and
carry the fingertips into the user's data, finger by finger, through the two per-finger normalisers
(the mapper and the classifier only ever see human-normalised positions, so this is the transfer they
need). It fixes scale and offset, not a rotated glove frame, and the operator's habits are not the
user's: real anchors matter most for the thumb (docs/decisions.md), so the CLI warns when it uses them.

- anchors: the paper's lateral and bending anchors (P1) of the simulated operator;
- contact: labelled pinch / non-pinch poses as the glove measures them (touching fingertips read
  ~1-2 cm apart), used when the recording has no `labels`.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.human.anchors import AnchorSet, human_anchors
from lerobot_anydexrt.human.data import HumanData
from lerobot_anydexrt.human.glove import SimulatedGlove
from lerobot_anydexrt.human.operator import SimulatedOperator, exploration_poses, synergy_poses, uniform_poses
from lerobot_anydexrt.human.pinch import pinch_set
from lerobot_anydexrt.retarget.normalization import Normalizer

# Poses of the simulated operator's free-motion cloud that fixes its normaliser.
CLOUD_POSES = 3000
CONTACT_POSES = 2000
# The approximated anchors are carried into the user's box widened this many times about its centre: a task
# recording spans less than the operator's range, so its box's edges are no anchor extremes (docs/decisions.md).
ANCHOR_SPREAD = 1.5


def simulated_free_motion(op: SimulatedOperator, glove: SimulatedGlove, n: int, rng: np.random.Generator) -> HumanData:
    """A glove recording of the operator moving freely (synergies, single-digit sweeps, uniform poses)."""
    k = n // 3
    q = np.concatenate([synergy_poses(op, k, rng), exploration_poses(op, k, rng), uniform_poses(op, n - 2 * k, rng)])
    return glove.measure(q).measured


def transfer(points: np.ndarray, source_cloud: np.ndarray, target_cloud: np.ndarray, spread: float = 1.0) -> np.ndarray:
    """Fingertips (..., F, 3) from the space of `source_cloud` (N, F, 3) into that of `target_cloud` (M, F, 3),
    whose box is widened `spread` times about its centre.

    Boxes along the wrist frame's axes, not the principal axes the mapper's normalisation uses: two
    differently shaped clouds share the wrist-frame convention, not their principal axes (the real-data
    task of `anydexrt bench` at full size, simulated anchors carried into the MediaPipe recording: Wuji
    end-to-end LMC 64.1 this way, 61.5 with principal axes, 2026-12-18).
    """
    source, target = (Normalizer.fit(c, principal_axes=False) for c in (source_cloud, target_cloud))
    return target.denormalize(spread * source.normalize(points))


def _operator_and_cloud(seed: int) -> tuple[SimulatedOperator, SimulatedGlove, HumanData, np.random.Generator]:
    op = SimulatedOperator.create(0)
    rng = np.random.default_rng(seed)
    glove = SimulatedGlove(op, seed=seed)
    return op, glove, simulated_free_motion(op, glove, CLOUD_POSES, rng), rng


def approximate_human_anchors(human: HumanData, seed: int = 0, spread: float = ANCHOR_SPREAD) -> AnchorSet:
    """The simulated operator's anchors, measured by the simulated glove, carried into `human`'s space (its box
    widened `spread` times)."""
    op, glove, cloud, rng = _operator_and_cloud(seed)
    anchors = human_anchors(op, rng, measure=glove.keypoints)
    moved = {
        kind: transfer(tips, cloud.fingertips, human.fingertips, spread) for kind, tips in anchors.hand_tips.items()
    }
    return AnchorSet(
        moved, dict(anchors.t), {**anchors.meta, "approximated_for": human.meta.get("source", "the human data")}
    )


def simulated_contact_data(human: HumanData, n: int = CONTACT_POSES, seed: int = 0) -> HumanData:
    """Labelled pinch / non-pinch glove measurements of the simulated operator, carried into `human`'s space."""
    op, glove, cloud, rng = _operator_and_cloud(seed)
    q, _ = pinch_set(op, n, rng)
    measured = glove.measure(q, held=True).measured
    tips = transfer(measured.fingertips, cloud.fingertips, human.fingertips)
    return HumanData(
        fingertips=tips, frames=measured.frames, labels=measured.labels, meta={"source": "simulated operator 0"}
    )
