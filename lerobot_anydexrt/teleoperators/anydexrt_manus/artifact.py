"""Which retargeter the teleoperator loads, and the embedded default when there is none.

Order: `--teleop.artifact` if given; else this id's calibration (written by `lerobot-calibrate`,
stored as a directory beside LeRobot's calibration files, never as `{id}.json`); else a retargeter
trained once from the simulated operator and cached, so the defaults run with no set-up at all.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import TYPE_CHECKING

from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.settings import cache_dir

if TYPE_CHECKING:
    from lerobot_anydexrt.human.data import HumanData

    from .config_anydexrt_manus import AnyDexRTManusConfig

logger = logging.getLogger("lerobot_anydexrt.teleop")
MANIFEST = "manifest.json"


def calibration_artifact_dir(calibration_dir: Path, teleop_id: str | None, hand: str) -> Path:
    """Where the calibration of `teleop_id` keeps the retargeter for `hand`."""
    return Path(calibration_dir) / f"{teleop_id or 'default'}.anydexrt" / Path(hand).stem


def default_artifact_dir(hand: str, seed: int) -> Path:
    return cache_dir() / "teleop-default" / f"{Path(hand).stem}-seed{seed}"


def resolve_artifact(config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None) -> Path:
    """The artifact directory to load; builds and caches the simulated-operator default when needed."""
    if config.artifact is not None:
        path = Path(config.artifact).expanduser()
        if not (path / MANIFEST).is_file():
            raise ArtifactError(f"No retargeter artifact at {path} (no {MANIFEST}); train one with `anydexrt train` or drop --teleop.artifact.")
        return path
    calibrated = calibration_artifact_dir(calibration_dir, teleop_id, config.hand)
    if (calibrated / MANIFEST).is_file():
        return calibrated
    default = default_artifact_dir(config.hand, config.seed)
    if not (default / MANIFEST).is_file():
        logger.warning(
            "No calibration for teleop id %r: training a retargeter for %s from the simulated operator (once, cached in %s). "
            "Run lerobot-calibrate for your own hand.",
            teleop_id, config.hand, default,
        )
        build_default_artifact(config.hand, config.seed, default)
    return default


def build_default_artifact(hand_name: str, seed: int, out: Path) -> Path:
    """Train a retargeter for `hand_name` on the built-in simulated operator and save it to `out`.

    Written to a sibling temp directory first and renamed, so a crash or a second process never
    leaves a half-written artifact in the cache.
    """
    import shutil
    import tempfile

    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.human.anchors import simulated_anchors
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.training import TrainConfig, train

    hand = load_hand(hand_name)
    human = simulated_operator_data(seed)
    trained = train(hand, human, simulated_anchors(human, seed=seed), TrainConfig(seed=seed))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        Retargeter.from_trained(trained, hand).save(tmp)
        if (out / MANIFEST).is_file():  # another process finished first
            return out
        shutil.rmtree(out, ignore_errors=True)
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def simulated_operator_data(seed: int, n_free: int = 6000, n_pinch: int = 120) -> HumanData:
    """Free-exploration and labelled pinch samples of the sim glove's operator (what a calibration collects).

    Pinch poses are solved by least squares (`human.pinch`, ~0.05-0.2 s each on 2 loaded cores), hence few.
    """
    import numpy as np

    from lerobot_anydexrt.human.data import HumanData
    from lerobot_anydexrt.human.operator import SimulatedOperator, exploration_poses, synergy_poses
    from lerobot_anydexrt.human.pinch import pinch_labels, pinch_set

    op = SimulatedOperator.create(0, population_seed=seed)
    rng = np.random.default_rng(seed)
    free = np.concatenate([synergy_poses(op, n_free * 2 // 3, rng), exploration_poses(op, n_free // 3, rng)])
    pinches, _ = pinch_set(op, n_pinch, rng)
    keypoints = op.skeleton.forward(np.concatenate([free, pinches]))
    return HumanData.from_keypoints(keypoints, labels=pinch_labels(keypoints).astype(np.float32), meta={"source": "anydexrt_manus default"})
