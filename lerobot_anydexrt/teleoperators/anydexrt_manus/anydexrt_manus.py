"""`AnyDexRTManus`: MANUS glove + Vive tracker -> AnyDexRT retargeting -> safety -> robot action.

Retargeting runs inside `get_action()` because LeRobot's stock record / teleoperate loops have no
processor hook (see `docs/teleop-recording.md`). The action holds every `anydexrt_flexiv_wuji` action
key plus the raw operator data (`glove.*` fingertips and palm length, `tracker.*` pose), which the robot lists in its
action features, so every recorded action keeps the glove frame it came from for later re-retargeting.

The retargeter artifact is this teleoperator's calibration; it is a directory, not LeRobot's
`{id}.json` of `MotorCalibration`s, so the JSON load / save hooks of the base class are overridden.
"""

from __future__ import annotations

import logging
import time
from contextlib import AbstractContextManager, nullcontext
from functools import cached_property
from itertools import chain
from pathlib import Path
from typing import Any

import numpy as np
from lerobot.teleoperators.teleoperator import Teleoperator
from lerobot.utils.decorators import check_if_already_connected, check_if_not_connected

from lerobot_anydexrt import sides
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.human.hand_size import palm_length
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji import features
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import Hemisphere

from . import poses
from .artifact import load_retargeter
from .config_anydexrt_manus import AnyDexRTManusConfig
from .glove import GloveSource, frame_fault, make_glove
from .glove.plausibility import implausible
from .safety import SafetyPipeline, State
from .tracker import Mounting, TrackerSource, make_tracker

logger = logging.getLogger("lerobot_anydexrt.teleop")


class AnyDexRTManus(Teleoperator):
    """Teleoperator `anydexrt_manus`; every setting is in `AnyDexRTManusConfig`."""

    config_class = AnyDexRTManusConfig
    name = "anydexrt_manus"

    def __init__(self, config: AnyDexRTManusConfig):
        super().__init__(config)
        self.config = config
        self.clock = time.monotonic
        self.faults = FaultLog(logger, "teleop")
        self.mounting = Mounting(
            poses.from_xyz_rpy(config.mounting.tracker_to_wrist_xyz, config.mounting.tracker_to_wrist_rpy_deg),
            poses.split(poses.from_xyz_rpy([0, 0, 0], config.mounting.world_to_base_rpy_deg))[1],
        )
        self.retargeter: Any = None
        self.glove: GloveSource | None = None
        self.tracker: TrackerSource | None = None
        self.safety: SafetyPipeline | None = None
        self._last_seq: int | None = None
        self._hand_target: np.ndarray | None = None
        self._raw_tips = np.zeros((5, 3))
        self._raw_tracker = poses.IDENTITY_POSE.copy()
        self._palm_m: float | None = None  # the palm the size match used
        self._tcp_sign = Hemisphere()
        self._thread_cap: Any = None  # threadpoolctl controller, made once the retargeter's libraries are loaded
        self._measure_palm = False
        self._stream: int | None = None  # the glove stream's owner (`GloveFrame.stream`)
        sides.claim("teleop", self.side, self, "--teleop.side")

    @property
    def side(self) -> str:
        """The hand this teleoperator serves (right / left)."""
        return self.config.side

    # The calibration is the artifact directory (resolved in `connect`), never `{id}.json`.
    def _load_calibration(self, fpath: Path | None = None) -> None:
        """Ignore LeRobot's `{id}.json`: it holds motor calibrations, this device has none."""

    def _save_calibration(self, fpath: Path | None = None) -> None:
        """Nothing to write: the retargeter artifact is saved by the calibration flow itself."""

    @cached_property
    def hand(self) -> Any:
        from lerobot_anydexrt.hands import load_hand  # start-up: pytorch-kinematics only once a hand is needed

        return load_hand(self.config.hand_name)

    @cached_property
    def action_features(self) -> dict[str, type]:
        return features.action_features(self.hand)

    @property
    def feedback_features(self) -> dict[str, type]:
        return {}

    @property
    def is_connected(self) -> bool:
        return self.safety is not None

    @property
    def is_calibrated(self) -> bool:
        return self.retargeter is not None

    def calibrate(self) -> None:
        """`lerobot-calibrate`: the guided anchor calibration of this id (`lerobot_anydexrt.calibration`), loaded."""
        from lerobot_anydexrt.calibration.session import calibrate_from_lerobot  # start-up: training, report

        calibrate_from_lerobot(self)
        self.load_retargeter()

    def load_retargeter(self) -> None:
        """Load this id's retargeter (building the simulated-operator default when there is none)."""
        self.retargeter = load_retargeter(self.config, self.calibration_dir, self.id, self.hand)
        if self.config.inference_threads:
            from threadpoolctl import ThreadpoolController

            self._thread_cap = ThreadpoolController()
        self._match_operator(self.config.operator_palm_m if self.config.size_match else None)
        self._measure_palm = self._palm_from_glove

    @property
    def _palm_from_glove(self) -> bool:
        """Whether the operator's palm is measured on the glove: size match on and no palm given."""
        return self.config.size_match and self.config.operator_palm_m is None

    def _match_operator(self, palm_m: float | None) -> None:
        """Scale the operator's hand to the retargeter's training hand (None: as measured)."""
        factor = self.retargeter.set_operator(palm_m)
        self._palm_m = palm_m
        if factor != 1.0:
            logger.info(
                "operator palm %.1f mm: hand scaled by %.3f to the retargeter's training hand", 1000 * palm_m, factor
            )

    def configure(self) -> None:
        """Nothing to configure on the glove side; kept for the LeRobot interface."""

    @check_if_already_connected
    def connect(self, calibrate: bool = True) -> None:
        """Start glove and tracker; load the retargeter unless connecting for calibration.

        `lerobot-calibrate` connects with `calibrate=False` and then runs `calibrate()`, which makes the
        retargeter itself: loading one first would train the simulated-operator default on a fresh machine
        before the operator sees the first prompt. Without it, `get_action()` loads it on first use.
        """
        if calibrate and not self.is_calibrated:
            self.load_retargeter()
        glove = make_glove(self.config, self.faults, self.clock)
        tracker = make_tracker(self.config, self.faults, self.clock)
        try:
            glove.start()
            tracker.start()
        except Exception:
            glove.stop()
            tracker.stop()
            raise
        self.glove, self.tracker = glove, tracker
        self._stream = None
        self._tcp_sign.reset()
        if self.retargeter is not None:
            self.retargeter.reset()
            self._measure_palm = self._palm_from_glove  # perhaps another operator
        self.safety = SafetyPipeline(
            self.config.safety,
            self.hand.lower,
            self.hand.upper,
            self.hand.neutral_q(),
            np.asarray(self.config.home_tcp, float),
            self.faults,
        )
        logger.info("%s connected (glove=%s, tracker=%s)", self, self.config.glove, self.config.tracker)

    @property
    def state(self) -> State:
        """The safety pipeline's state (waiting, engaged, holding, stopped)."""
        assert self.safety is not None
        return self.safety.state

    @check_if_not_connected
    def get_action(self) -> dict[str, float]:
        assert self.glove is not None and self.tracker is not None and self.safety is not None
        if self.retargeter is None:  # connected with calibrate=False
            self.load_retargeter()
        try:
            cmd = self._step()
        except Exception as exc:  # a transient fault never escapes the control loop: hold the last command
            self.faults.report(f"teleop.error.{type(exc).__name__}", f"{exc}; holding the last command")
            cmd = self.safety.command
        values = chain(
            self._tcp_sign.keep(cmd.tcp).tolist(),
            cmd.hand_q.tolist(),
            self._raw_tips.ravel().tolist(),
            self._raw_tracker.tolist(),
            [self._palm_m or 0.0],
        )
        return dict(zip(self.action_features, values, strict=True))

    def _step(self):
        """Newest glove target and wrist pose through the safety pipeline: this tick's command."""
        assert self.glove is not None and self.tracker is not None and self.safety is not None
        hand_target = self._glove_target()
        sample = self.tracker.latest()
        wrist = None
        if sample is not None:
            self._raw_tracker = sample.pose
            wrist = self.mounting.wrist_in_base(sample.pose)
        return self.safety.step(self.clock(), hand_target, wrist, self.glove.age(), self.tracker.age())

    def _glove_target(self) -> np.ndarray | None:
        """Retarget the newest glove frame once; None when there is no trusted frame."""
        assert self.glove is not None
        frame = self.glove.latest()
        if frame is None:
            return None
        if frame.seq == self._last_seq:
            return self._hand_target
        self._last_seq = frame.seq
        fault = frame_fault(frame.points, frame.wrist_pose)
        if fault is None:
            reason = implausible(frame.points, self._palm_m if frame.keypoints is not None else self._reference_palm)
            fault = None if reason is None else "implausible"
        if fault is not None:
            self.faults.report(f"glove.{fault}", f"frame {frame.seq} rejected")
            self._hand_target = None
            return None
        if frame.stream != self._stream:
            self._new_stream(frame.stream)
        if self._measure_palm and frame.keypoints is not None:
            self._measure_palm = False  # once per session: a scale that changed mid-stream would jump the hand
            self._palm_from(frame.keypoints)
        try:
            with self._inference_threads():
                q = np.asarray(self.retargeter.retarget(frame.fingertips), dtype=np.float64)
        except AnyDexRTError as exc:
            self.faults.report("retarget.error", str(exc))
            q = None
        except Exception as exc:  # a damaged artifact or a bug: no command from this frame, the loop goes on
            self.faults.report(f"retarget.exception.{type(exc).__name__}", str(exc))
            self.retargeter.reset()
            q = None
        if q is not None and (q.shape != (len(self.hand.joint_names),) or not np.all(np.isfinite(q))):
            self.faults.report("retarget.nonfinite", "retargeter output rejected")
            q = None
        self._raw_tips = frame.fingertips.copy()
        self._hand_target = q
        return q

    @property
    def _reference_palm(self) -> float | None:
        """The palm fingertip-only frames are checked against: the operator's, else the training hand's."""
        return self._palm_m or getattr(self.retargeter, "palm_length_m", None)

    def _inference_threads(self) -> AbstractContextManager:
        """BLAS / OpenMP threads capped at `inference_threads` for one retargeting call."""
        if self._thread_cap is None:
            return nullcontext()
        return self._thread_cap.limit(limits=self.config.inference_threads)

    def _new_stream(self, stream: int) -> None:
        """Another sender owns the glove stream: stop, re-engage under the gate, measure the new operator."""
        assert self.safety is not None
        if self._stream is not None:
            self.safety.restart("the glove stream changed sender")
            self.retargeter.reset()
            if self._palm_from_glove:  # perhaps another operator: unscaled until their palm is measured
                self._match_operator(None)
                self._measure_palm = True
        self._stream = stream

    def _palm_from(self, keypoints: np.ndarray) -> None:
        """The size match from one trusted frame's wrist to middle knuckle (plausible: `glove.plausibility`)."""
        self._match_operator(float(palm_length(keypoints)))

    def send_feedback(self, feedback: dict[str, Any]) -> None:
        """The glove has no actuators; feedback is ignored."""

    @check_if_not_connected
    def disconnect(self) -> None:
        assert self.glove is not None and self.tracker is not None
        self.glove.stop()
        self.tracker.stop()
        counts = self.faults.counts()
        if counts:
            logger.info("%s faults this session: %s", self, counts)
        self.glove = self.tracker = self.safety = None
        sides.release(self)
