"""The safety pipeline between retargeting and the robot command.

Order per step: input check -> freshness watchdog -> engage gate (with the arm clutch) -> smoothing ->
joint-limit and workspace clamps -> per-step velocity limit. The output is always a complete, finite
command: when anything is wrong the pipeline repeats the last command it sent, so a fault can delay
motion but never produce a jump. Every fault is transient: an unusable input (NaN, wrong shape, a zero
quaternion) counts as no input, so the pipeline holds, stops after `stop_after_s` without a sane input,
and follows again under the engage rules once inputs are sane. State changes and refusals are counted
in the `FaultLog`.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from enum import Enum

import numpy as np

from lerobot_anydexrt.faults import FaultLog
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.pose import (
    join,
    normalized,
    quat,
    quat_from_rotvec,
    quat_inv,
    quat_mul,
    quat_to_rotvec,
)

from .config_anydexrt_manus import SafetyConfig

logger = logging.getLogger("lerobot_anydexrt.teleop")


class State(Enum):
    WAITING = "waiting"  # never engaged, or disengaged by the operator
    ENGAGED = "engaged"  # following the operator
    HOLDING = "holding"  # engaged, inputs briefly stale: repeat the last command
    STOPPED = "stopped"  # inputs stale too long: disengaged, re-engage required


@dataclass(frozen=True)
class Command:
    """What goes to the robot: hand joint targets (D,) and the TCP target pose (7,)."""

    hand_q: np.ndarray
    tcp: np.ndarray


class Clutch:
    """Relative arm motion: TCP = TCP at engage + (wrist now - wrist at engage), scaled, in base axes."""

    def __init__(self, scale: float) -> None:
        self.scale = scale
        self._wrist0: np.ndarray | None = None
        self._tcp0: np.ndarray | None = None

    def anchor(self, wrist: np.ndarray, tcp: np.ndarray) -> None:
        self._wrist0, self._tcp0 = np.array(wrist, dtype=float), np.array(tcp, dtype=float)

    def target(self, wrist: np.ndarray) -> np.ndarray:
        assert self._wrist0 is not None and self._tcp0 is not None, "anchor() first"
        w0, t0 = self._wrist0, self._tcp0
        delta = quat_mul(quat(wrist), quat_inv(quat(w0)))
        return join(t0[:3] + self.scale * (wrist[:3] - w0[:3]), quat_mul(delta, quat(t0)))


class SafetyPipeline:
    """Turns retargeted hand targets and wrist poses into safe commands; see the module docstring."""

    def __init__(
        self,
        cfg: SafetyConfig,
        lower: np.ndarray,
        upper: np.ndarray,
        home_q: np.ndarray,
        home_tcp: np.ndarray,
        faults: FaultLog,
    ) -> None:
        self.cfg = cfg
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.faults = faults
        self.clutch = Clutch(cfg.arm_scale)
        self.state = State.WAITING
        self._ws_min = np.asarray(cfg.workspace_min, float)
        self._ws_max = np.asarray(cfg.workspace_max, float)
        home_q = np.clip(np.asarray(home_q, float), self.lower, self.upper)
        home = normalized(np.asarray(home_tcp, float))
        assert home is not None, "home_tcp needs a non-zero quaternion"
        self._cmd = Command(home_q, home)
        self._smooth = self._cmd
        self._fresh_since: float | None = None
        self._last_time: float | None = None
        self._engage_requested = cfg.auto_engage
        # The pose gate applies once the hand has followed the operator (see `_try_engage`).
        self._followed = False
        self._sane_at: float | None = None  # when both inputs were last usable

    @property
    def command(self) -> Command:
        return self._cmd

    def engage(self) -> None:
        """Ask to engage (the gate still applies); needed after a stop when `auto_engage` is off."""
        self._engage_requested = True

    def disengage(self) -> None:
        """Stop following the operator; the robot holds the last command."""
        self.state = State.WAITING
        self._engage_requested = self.cfg.auto_engage
        self._fresh_since = None

    def restart(self, reason: str) -> None:
        """The input stream changed hands (another sender, another operator): stop and re-engage under the gate."""
        if self.state in (State.ENGAGED, State.HOLDING):
            self.faults.report("safety.stop", f"{reason}: stopped, re-engage required")
            self.state = State.STOPPED
        self._engage_requested = self.cfg.auto_engage
        self._fresh_since = None

    def _usable_hand(self, hand_target: np.ndarray | None) -> np.ndarray | None:
        if hand_target is None:
            return None
        q = np.asarray(hand_target, dtype=float)
        if q.shape != self.lower.shape or not np.all(np.isfinite(q)):
            self.faults.report("safety.input.hand", "hand target of the wrong shape or not finite: no input")
            return None
        return q

    def _usable_wrist(self, wrist: np.ndarray | None) -> np.ndarray | None:
        if wrist is None:
            return None
        pose = np.asarray(wrist, dtype=float)
        unit = normalized(pose) if pose.shape == (7,) and np.all(np.isfinite(pose)) else None
        if unit is None:
            self.faults.report("safety.input.wrist", "wrist pose not finite or with a zero quaternion: no input")
        return unit

    def step(
        self,
        now: float,
        hand_target: np.ndarray | None,
        wrist: np.ndarray | None,
        glove_age: float,
        tracker_age: float,
    ) -> Command:
        """One control step. `None` targets mean "no trusted input this step"; ages are in seconds."""
        hand_target, wrist = self._usable_hand(hand_target), self._usable_wrist(wrist)
        if hand_target is not None and wrist is not None:
            self._sane_at = now
        # Unusable inputs age like missing ones, so a stream of garbage stops the robot like silence does.
        insane_for = 0.0 if self._sane_at is None else now - self._sane_at
        age = max(glove_age, tracker_age, insane_for)
        fresh = hand_target is not None and wrist is not None and age <= self.cfg.hold_after_s
        self._watchdog(age, fresh)
        if self.state in (State.WAITING, State.STOPPED):
            self._try_engage(now, hand_target, wrist, fresh)
        if self.state is State.ENGAGED:
            self._cmd = self._follow(now, hand_target, wrist)
        self._last_time = now
        return self._cmd

    def _watchdog(self, age: float, fresh: bool) -> None:
        if self.state not in (State.ENGAGED, State.HOLDING):
            return
        if age > self.cfg.stop_after_s:
            self.state = State.STOPPED
            self._engage_requested = self.cfg.auto_engage
            self._fresh_since = None
            self.faults.report("safety.stop", f"inputs stale for {age:.2f} s: stopped, re-engage required")
        elif not fresh:
            if self.state is State.ENGAGED:
                self.faults.report("safety.hold", "inputs stale or invalid: holding the last command")
            self.state = State.HOLDING
        else:
            self.state = State.ENGAGED

    def _try_engage(self, now: float, hand_target: np.ndarray | None, wrist: np.ndarray | None, fresh: bool) -> None:
        if not fresh:
            self._fresh_since = None
            return
        if self._fresh_since is None:
            self._fresh_since = now
        if not self._engage_requested or now - self._fresh_since < self.cfg.engage_delay_s:
            return
        assert hand_target is not None and wrist is not None
        # Re-engaging (after a stop or a disengage) needs the operator near the pose the hand was left in,
        # which may be holding an object. The first engage has no such pose: the home pose is not one an
        # operator's hand retargets to (Wuji: the relaxed thumb bends the thumb IP 1.0-1.2 rad from it),
        # so the hand moves from home to the operator under the smoothing and velocity limits.
        gap = float(np.max(np.abs(np.clip(hand_target, self.lower, self.upper) - self._cmd.hand_q)))
        if self._followed and gap > self.cfg.engage_max_joint_error_rad:
            self.faults.report(
                "safety.engage_refused",
                f"hand pose {gap:.2f} rad from where the robot hand was left; match that pose to re-engage",
            )
            return
        self.clutch.anchor(wrist, self._cmd.tcp)
        self._smooth = self._cmd
        self.state = State.ENGAGED
        self._followed = True
        logger.info("teleop engaged")

    def _follow(self, now: float, hand_target: np.ndarray, wrist: np.ndarray) -> Command:
        cfg = self.cfg
        a = cfg.smoothing_alpha
        # smoothing (exponential, on the raw targets)
        q = self._smooth.hand_q + a * (np.asarray(hand_target, float) - self._smooth.hand_q)
        target = self.clutch.target(wrist)
        p_s, r_s = self._smooth.tcp[:3], quat(self._smooth.tcp)
        p = p_s + a * (target[:3] - p_s)
        rx, ry, rz = quat_to_rotvec(quat_mul(quat_inv(r_s), quat(target)))
        r = quat_mul(r_s, quat_from_rotvec((a * rx, a * ry, a * rz)))
        smooth = Command(q, join(p, r))
        # clamps
        q = np.clip(q, self.lower, self.upper)
        p = np.clip(p, self._ws_min, self._ws_max)
        # per-step velocity limit against the last command actually sent
        dt = cfg.max_step_s if self._last_time is None else min(max(now - self._last_time, 0.0), cfg.max_step_s)
        q_prev = self._cmd.hand_q
        p_prev, r_prev = self._cmd.tcp[:3], quat(self._cmd.tcp)
        q = q_prev + np.clip(q - q_prev, -cfg.max_joint_vel * dt, cfg.max_joint_vel * dt)
        step = p - p_prev
        dist, max_dist = math.sqrt(float(step @ step)), cfg.max_linear_vel * dt
        if dist > max_dist:
            p = p_prev + step * (max_dist / dist)
        rx, ry, rz = quat_to_rotvec(quat_mul(quat_inv(r_prev), r))
        angle, max_angle = math.sqrt(rx * rx + ry * ry + rz * rz), cfg.max_angular_vel * dt
        if angle > max_angle and angle > 0:
            k = max_angle / angle
            r = quat_mul(r_prev, quat_from_rotvec((rx * k, ry * k, rz * k)))
        cmd = Command(q, join(p, r))
        if not (np.all(np.isfinite(cmd.hand_q)) and np.all(np.isfinite(cmd.tcp)) and np.all(np.isfinite(smooth.tcp))):
            self.faults.report("safety.nonfinite", "non-finite command suppressed")
            return self._cmd  # the smoothing state stays finite, so the next sane input is followed
        self._smooth = smooth
        return cmd
