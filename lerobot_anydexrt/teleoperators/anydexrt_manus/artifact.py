"""Which retargeter the teleoperator loads, and the embedded default when there is none.

Order: `--teleop.artifact` if given; else this id's calibration (written by `lerobot-calibrate`,
stored as a directory beside LeRobot's calibration files, never as `{id}.json`); else a retargeter
trained once from the simulated operator and cached, so the defaults run with no set-up at all.
"""

from __future__ import annotations

import logging
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.settings import cache_dir

if TYPE_CHECKING:
    from lerobot_anydexrt.hands import HandModel
    from lerobot_anydexrt.human.anchors import AnchorSet
    from lerobot_anydexrt.human.data import HumanData
    from lerobot_anydexrt.retarget import Retargeter

    from .config_anydexrt_manus import AnyDexRTManusConfig

logger = logging.getLogger("lerobot_anydexrt.teleop")
# The default is built inside the first `lerobot-record` / `-teleoperate` run, so it trains on a short
# schedule: 100 Adam steps of 1024 points per finger (half the steps and batch of `TrainConfig`'s
# 200 x 2048): 33 s of training measured on 2 cores at load 6.5 (plus ~20 s for the solver's pinch
# templates); `lerobot-calibrate` or `anydexrt train` give the full schedule.
DEFAULT_SCHEDULE = {"epochs": 10, "points_per_epoch": 10_240, "batch_size": 1024}
# Glove frames of free motion and labelled pinch / non-pinch poses the default trains on.
DEFAULT_FREE_POSES = 6000
DEFAULT_CONTACT_POSES = 1000


def default_artifact_dir(hand: str, glove_preset: str, seed: int) -> Path:
    """Cache directory of the simulated-operator default for this hand, glove preset and seed, and for
    this version of the method code (`provenance.code_fingerprint`): an upgrade trains a fresh default
    instead of loading one made by older code."""
    from lerobot_anydexrt.provenance import code_fingerprint

    return cache_dir() / "teleop-default" / f"{Path(hand).stem}-{glove_preset}-seed{seed}-{code_fingerprint()}"


def calibrated_artifact_dir(config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None) -> Path:
    """Where `lerobot-calibrate` stores this teleop id's retargeter for the configured hand."""
    return store.artifact_dir(store.calibration_folder(calibration_dir, teleop_id), config.hand_name)


def resolve_artifact(config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None) -> Path:
    """The artifact directory to load; builds and caches the simulated-operator default when needed."""
    from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE

    if config.artifact is not None:
        path = Path(config.artifact).expanduser()
        if not (path / MANIFEST_FILE).is_file():
            raise ArtifactError(
                f"No retargeter artifact at {path} (no {MANIFEST_FILE}); train one with `anydexrt train` or drop --teleop.artifact."
            )
        return path
    calibrated = calibrated_artifact_dir(config, calibration_dir, teleop_id)
    if (calibrated / MANIFEST_FILE).is_file():
        return calibrated
    default = default_artifact_dir(config.hand_name, config.glove_preset, config.seed)
    if not (default / MANIFEST_FILE).is_file():
        logger.warning(
            "No calibration for teleop id %r: training a retargeter for %s from the simulated operator (once, cached in %s). "
            "Run lerobot-calibrate for your own hand.",
            teleop_id,
            config.hand_name,
            default,
        )
        build_default_artifact(config.hand_name, config.glove_preset, config.seed, default)
    return default


def load_retargeter(
    config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None, hand: HandModel
) -> Retargeter:
    """The retargeter `resolve_artifact` picks, loaded for `hand`.

    A cached simulated-operator default that no longer loads (written by an older version of the
    package, or for a changed hand model) is rebuilt once; a user's own artifact or calibration never is:
    its error reaches the user, for a calibration with the command that re-trains it from its captures.
    """
    from lerobot_anydexrt.retarget import Retargeter

    path = resolve_artifact(config, calibration_dir, teleop_id)
    try:
        return Retargeter.load(path, hand=hand)
    except ArtifactError as exc:
        if config.artifact is None and path == calibrated_artifact_dir(config, calibration_dir, teleop_id):
            raise ArtifactError(
                f"{exc} It belongs to the calibration of {teleop_id!r}: `anydexrt train --from-calibration {teleop_id} "
                f"--hand {config.hand_name}` re-trains it from the stored captures (no glove needed)."
            ) from None
        if path != default_artifact_dir(config.hand_name, config.glove_preset, config.seed):
            raise
        logger.warning("The cached default retargeter in %s no longer loads (%s); rebuilding it.", path, exc)
        shutil.rmtree(path, ignore_errors=True)
        return Retargeter.load(resolve_artifact(config, calibration_dir, teleop_id), hand=hand)


def build_default_artifact(hand_name: str, glove_preset: str, seed: int, out: Path) -> Path:
    """Train a retargeter for `hand_name` on the sim glove's operator, measured by the sim glove, and save it.

    The data are what a calibration collects, seen through the same simulated glove session the `sim`
    backend streams from (same operator, preset and seed), so the default is that glove's calibration.
    Written to a sibling temp directory first and renamed, so a crash or a second process never leaves
    a half-written artifact in the cache.
    """
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE
    from lerobot_anydexrt.retarget.training import TrainConfig, train

    hand = load_hand(hand_name)
    human, anchors, contact = simulated_calibration_data(glove_preset, seed)
    config = TrainConfig(seed=seed, progress=False, **DEFAULT_SCHEDULE)
    trained = train(hand, human, anchors, config, contact)
    logger.info("Trained the default %s retargeter in %.1f s.", hand.name, trained.train_seconds)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}-", dir=out.parent))
    try:
        Retargeter.from_trained(trained, hand).save(tmp)
        if (out / MANIFEST_FILE).is_file():  # another process finished first
            return out
        shutil.rmtree(out, ignore_errors=True)
        tmp.rename(out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def simulated_calibration_data(glove_preset: str, seed: int) -> tuple[HumanData, AnchorSet, HumanData]:
    """Free motion, the paper's anchors and labelled pinch / non-pinch poses of the sim glove's operator.

    All three are measured by one `SimulatedGlove` session of the sim backend's operator (anchors held
    still, so without dropped frames), as a calibration through that glove would record them.
    """
    import numpy as np

    from lerobot_anydexrt.human.anchors import human_anchors
    from lerobot_anydexrt.human.pinch import pinch_set
    from lerobot_anydexrt.retarget.simulated_guidance import simulated_free_motion

    from .glove.sim import sim_glove_session

    glove = sim_glove_session(glove_preset, seed)
    rng = np.random.default_rng(seed)
    human = simulated_free_motion(glove.operator, glove, DEFAULT_FREE_POSES, rng)
    anchors = human_anchors(glove.operator, rng, measure=glove.keypoints)
    pinch_q, _ = pinch_set(glove.operator, DEFAULT_CONTACT_POSES, rng)
    return human, anchors, glove.measure(pinch_q, held=True).measured
