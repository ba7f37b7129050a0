"""Which retargeter the teleoperator loads, and the embedded default when there is none.

Order: `--teleop.artifact` if given; else this id's calibration (written by `lerobot-calibrate`,
stored as a directory beside LeRobot's calibration files, never as `{id}.json`); else, without an id or
with `--teleop.default_retargeter=true`, a retargeter trained once from the simulated operator and cached,
so the defaults run with no set-up at all. An id with no calibration is an error (a mistyped id must not
silently train the default), found when the config is built, before LeRobot writes anything.
"""

from __future__ import annotations

import logging
import shutil
import sys
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from lerobot_anydexrt.calibration import store
from lerobot_anydexrt.calibration.store import CalibrationError
from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.provenance import code_fingerprint
from lerobot_anydexrt.settings import cache_dir

if TYPE_CHECKING:
    from lerobot_anydexrt.hands import HandModel
    from lerobot_anydexrt.human.anchors import AnchorSet
    from lerobot_anydexrt.human.data import HumanData
    from lerobot_anydexrt.retarget import Retargeter

    from .config_anydexrt_manus import AnyDexRTManusConfig

# The retargeter, hand models and trainer are imported inside the functions that use them: LeRobot's plugin
# discovery imports this module with the teleoperator (start-up time).
logger = logging.getLogger("lerobot_anydexrt.teleop")
# The default is built inside the first `lerobot-record` / `-teleoperate` run, so it trains on a short
# schedule: 100 Adam steps of 1024 points per finger, half of `TrainConfig`'s (time: docs/decisions.md);
# `lerobot-calibrate` or `anydexrt train` give the full schedule.
DEFAULT_SCHEDULE = {"epochs": 10, "points_per_epoch": 10_240, "batch_size": 1024}
# Glove frames of free motion and labelled pinch / non-pinch poses the default trains on.
DEFAULT_FREE_POSES = 6000
DEFAULT_CONTACT_POSES = 1000


def default_artifact_dir(hand: str, glove_preset: str, seed: int) -> Path:
    """Cache directory of the simulated-operator default for this hand, glove preset and seed, and for
    this version of the method code (`provenance.code_fingerprint`): an upgrade trains a fresh default
    instead of loading one made by older code."""
    return cache_dir() / "teleop-default" / f"{Path(hand).stem}-{glove_preset}-seed{seed}-{code_fingerprint()}"


def calibrated_artifact_dir(config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None) -> Path:
    """Where `lerobot-calibrate` stores this teleop id's retargeter for the configured hand."""
    return store.artifact_dir(store.calibration_folder(calibration_dir, teleop_id), config.hand_name)


def default_calibration_dir() -> Path:
    """Where LeRobot's `Teleoperator` puts this teleoperator's calibrations when the config names none."""
    from lerobot.utils.constants import HF_LEROBOT_CALIBRATION, TELEOPERATORS

    return HF_LEROBOT_CALIBRATION / TELEOPERATORS / "anydexrt_manus"


def check_retargeter_source(config: AnyDexRTManusConfig) -> None:
    """Raise unless the retargeter `resolve_artifact` would load exists or is the default on purpose.

    Skipped inside `lerobot-calibrate`, which creates the calibration of the id it is given.
    """
    from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE

    if config.artifact is not None:
        _given_artifact(config.artifact)
        return
    if config.id is None or config.default_retargeter or "lerobot.scripts.lerobot_calibrate" in sys.modules:
        return
    calibration_dir = Path(config.calibration_dir) if config.calibration_dir else default_calibration_dir()
    folder = store.calibration_folder(calibration_dir, config.id)
    if (calibrated_artifact_dir(config, calibration_dir, config.id) / MANIFEST_FILE).is_file():
        return
    if folder.is_dir():
        raise CalibrationError(
            f"The calibration of --teleop.id={config.id!r} has no retargeter for {config.hand!r}; "
            f"`anydexrt train --from-calibration {config.id} --hand {config.hand}` trains it from the stored captures."
        )
    raise CalibrationError(
        f"--teleop.id={config.id!r} has no calibration in {calibration_dir}; calibrate it with "
        f"`lerobot-calibrate --teleop.type=anydexrt_manus --teleop.id={config.id}`, or add "
        "--teleop.default_retargeter=true to use the simulated operator's retargeter."
    )


def _given_artifact(artifact: str | Path) -> Path:
    """`--teleop.artifact` as a path, after checking it holds a retargeter."""
    from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE

    path = Path(artifact).expanduser()
    if not (path / MANIFEST_FILE).is_file():
        raise ArtifactError(
            f"--teleop.artifact={str(path)!r} is no retargeter artifact (no {MANIFEST_FILE}); train one with "
            "`anydexrt train` or drop --teleop.artifact."
        )
    return path


def resolve_artifact(config: AnyDexRTManusConfig, calibration_dir: Path, teleop_id: str | None) -> Path:
    """The artifact directory to load; builds and caches the simulated-operator default when needed."""
    from lerobot_anydexrt.retarget.artifact import MANIFEST_FILE

    if config.artifact is not None:
        return _given_artifact(config.artifact)
    calibrated = calibrated_artifact_dir(config, calibration_dir, teleop_id)
    if (calibrated / MANIFEST_FILE).is_file():
        return calibrated
    default = default_artifact_dir(config.hand_name, config.glove_preset, config.seed)
    if not (default / MANIFEST_FILE).is_file():
        logger.warning(
            "Training the simulated operator's retargeter for %s (once, cached in %s); run lerobot-calibrate "
            "for your own hand.",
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
