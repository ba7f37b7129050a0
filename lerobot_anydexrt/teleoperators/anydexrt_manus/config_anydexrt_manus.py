"""Configuration of the `anydexrt_manus` teleoperator (`--teleop.type=anydexrt_manus`).

Every field is a `--teleop.<field>=...` flag of lerobot-record / -teleoperate; the safety settings
are nested (`--teleop.safety.max_joint_vel=3`). The defaults run with no hardware at all: simulated
glove and tracker, the Wuji hand, and a retargeter built from the simulated operator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lerobot.teleoperators.config import TeleoperatorConfig

from lerobot_anydexrt.calibration.settings import CalibrationSettings
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.human.glove import PRESETS  # lazy: keeps plugin discovery light
from lerobot_anydexrt.human.hand_size import PLAUSIBLE_PALM_M, is_plausible_palm

GLOVES = ("sim", "replay", "live")
TRACKERS = ("sim", "openvr", "none")
LIVE_FORMATS = ("anydexrt", "geort", "bidex")
LIVE_TRANSPORTS = ("udp", "zmq")


class TeleopConfigError(AnyDexRTError):
    """A teleoperator setting is out of range. Not a ValueError: draccus replaces a ValueError or TypeError from
    a config's constructor by "Couldn't instantiate class ...", and passes any other exception's message on."""


def check_robot_side(teleop_side: str) -> None:
    """The teleoperator's side (right, left or both) against the robot config LeRobot built just before.

    The parts of a two-handed teleoperator are not judged (it checks itself), nor is a one-handed config
    beside a two-handed robot (draccus may build a part from flags); the device refuses that pair when built.
    """
    from lerobot_anydexrt import sides
    from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import configured_side

    if sides.in_composition():
        return
    robot_side = configured_side()
    if robot_side is None or robot_side == teleop_side or (robot_side == "both" and teleop_side != "both"):
        return
    raise TeleopConfigError(
        f"the teleop serves {sides.describe(teleop_side)} but the robot {sides.describe(robot_side)}; give both "
        "the same side (--teleop.side and --robot.side), or use the two-handed types for both"
    )


@dataclass
class SafetyConfig:
    """Safety pipeline settings; the defaults are conservative for a first session with a real robot."""

    # Freshness watchdog: stale glove or tracker -> hold the last command; longer -> stop (re-engage).
    hold_after_s: float = 0.1
    stop_after_s: float = 0.5
    # Engage gate: engage after inputs were fresh this long; re-engage (after a stop or disengage) only
    # with the retargeted hand this near the pose the robot hand was left in.
    auto_engage: bool = True
    engage_delay_s: float = 0.5
    engage_max_joint_error_rad: float = 0.8
    # Exponential smoothing factor per step (1 = off, smaller = smoother and laggier).
    smoothing_alpha: float = 0.5
    # Per-step velocity limits (applied with the measured step time, capped at max_step_s).
    max_joint_vel: float = 5.0  # rad/s per hand joint
    max_linear_vel: float = 0.25  # m/s of the TCP
    max_angular_vel: float = 1.0  # rad/s of the TCP
    max_step_s: float = 0.05
    # Workspace box of the TCP target in the arm base frame (metres) and the wrist -> TCP motion scale.
    workspace_min: list[float] = field(default_factory=lambda: [0.25, -0.45, 0.05])
    workspace_max: list[float] = field(default_factory=lambda: [0.80, 0.45, 0.75])
    arm_scale: float = 1.0


@dataclass
class MountingConfig:
    """Fixed transforms: tracker -> wrist (the strap), and the tracking world's axes in the arm base frame."""

    tracker_to_wrist_xyz: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    tracker_to_wrist_rpy_deg: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    # SteamVR's standing universe is +y up; the arm base is +z up.
    world_to_base_rpy_deg: list[float] = field(default_factory=lambda: [90.0, 0.0, 0.0])


@TeleoperatorConfig.register_subclass("anydexrt_manus")
@dataclass
class AnyDexRTManusConfig(TeleoperatorConfig):
    """MANUS glove + Vive tracker teleoperator with AnyDexRT retargeting inside `get_action()`."""

    # Glove backend: sim (simulated operator), replay (a file or dataset episode), live (UDP / ZMQ).
    glove: str = "sim"
    # Wrist tracker backend: sim, openvr (Vive tracker via SteamVR, the `vive` extra) or none.
    tracker: str = "sim"
    # Robot hand to retarget to: a built-in hand name or a hand spec path.
    hand: str = "wuji"
    # Which hand wears the glove and which robot hand it drives: right or left (a built-in hand's left
    # model, e.g. `wuji_left`; the left glove's data are mirrored into the right-hand convention).
    side: str = "right"
    # Trained retargeter directory; default: this id's calibration (`lerobot-calibrate`). Without an id, or
    # with `default_retargeter=true` for an id that has no calibration, one built from the simulated operator.
    artifact: Path | None = None
    default_retargeter: bool = False
    # replay: a human-data file (.npz / .npy) or a LeRobotDataset root, with the episode to replay.
    replay_path: Path | None = None
    replay_episode: int = 0
    replay_loop: bool = True
    # live: where the MANUS SDK client sends datagrams (docs/glove-protocol.md).
    live_host: str = "127.0.0.1"
    live_port: int = 9870
    live_format: str = "anydexrt"
    live_transport: str = "udp"
    # live: a file holding the shared key the sender signs datagrams with (also $ANYDEXRT_GLOVE_KEY); with a
    # key, unsigned or wrongly signed datagrams are dropped (docs/glove-protocol.md, version 2).
    live_key_file: Path | None = None
    # openvr: serial number of the Vive tracker on the wrist (empty: the first generic tracker).
    tracker_serial: str = ""
    mounting: MountingConfig = field(default_factory=MountingConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    # The guided calibration run by lerobot-calibrate (`--teleop.calibration.anchor_lambda=1.5`, ...).
    calibration: CalibrationSettings = field(default_factory=CalibrationSettings)
    # TCP target before the first engage (x, y, z, qw, qx, qy, qz in the arm base frame): set it to the
    # arm's pose at start-up (the default is the mock arm's home, tool pointing down).
    home_tcp: list[float] = field(default_factory=lambda: [0.55, 0.0, 0.35, 0.0, 0.0, 1.0, 0.0])
    # Frame rate of the sim glove and of human-data replay (Hz); seed of the simulated operator.
    glove_rate: float = 100.0
    seed: int = 0
    # Error model of the sim glove (`lerobot_anydexrt.human.glove`): ideal, manus or noisy.
    glove_preset: str = "manus"
    # The operator's hand is scaled to the retargeter's training hand (`Retargeter.set_operator`): a
    # retargeter trained on someone else's hand (the simulated-operator default, a colleague's
    # calibration) then fits them. Their palm (wrist to middle knuckle, metres) is measured on the first
    # trusted glove frame with keypoints unless `operator_palm_m` gives it; `size_match=false` never scales.
    size_match: bool = True
    operator_palm_m: float | None = None
    # BLAS / OpenMP threads of the per-frame retargeting (0: the libraries' defaults). One thread is the
    # fastest for a single frame; more spin on shared cores and slow a 100 Hz loop (docs/bench-teleop.md).
    # Only the retargeting call is capped: a policy or training in the same process keeps its threads.
    inference_threads: int = 1

    def __post_init__(self) -> None:
        for name, value, allowed in (
            ("glove", self.glove, GLOVES),
            ("tracker", self.tracker, TRACKERS),
            ("live_format", self.live_format, LIVE_FORMATS),
            ("live_transport", self.live_transport, LIVE_TRANSPORTS),
        ):
            if value not in allowed:
                raise TeleopConfigError(f"--teleop.{name}={value!r} is not one of {', '.join(allowed)}")

        if self.glove_preset not in PRESETS:
            raise TeleopConfigError(f"--teleop.glove_preset={self.glove_preset!r} is not one of {', '.join(PRESETS)}")

        if self.operator_palm_m is not None and not is_plausible_palm(self.operator_palm_m):
            raise TeleopConfigError(
                f"--teleop.operator_palm_m={self.operator_palm_m} is not a palm length in metres "
                f"({PLAUSIBLE_PALM_M[0]}-{PLAUSIBLE_PALM_M[1]})"
            )
        if self.glove == "replay" and self.replay_path is None:
            raise TeleopConfigError(
                "--teleop.glove=replay needs --teleop.replay_path (a human-data file or a dataset root)"
            )
        if self.glove == "replay" and not Path(self.replay_path).expanduser().exists():
            raise TeleopConfigError(
                f"--teleop.replay_path={str(self.replay_path)!r} does not exist; "
                "give a human-data file or a dataset root"
            )
        if not self.glove_rate > 0:
            raise TeleopConfigError(f"--teleop.glove_rate={self.glove_rate} must be a positive frame rate in Hz")
        if self.replay_episode < 0:
            raise TeleopConfigError(
                f"--teleop.replay_episode={self.replay_episode} must be an episode index (0, 1, ...)"
            )
        if self.inference_threads < 0:
            raise TeleopConfigError(
                f"--teleop.inference_threads={self.inference_threads} must be 0 (library defaults) or a thread count"
            )
        if not 0 < self.live_port < 65536:
            raise TeleopConfigError(f"--teleop.live_port={self.live_port} must be a UDP / TCP port in 1-65535")
        from lerobot_anydexrt.hands import check_hand_choice
        from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.config_anydexrt_flexiv_wuji import configured_hand_kind

        check_hand_choice(self.hand, "--teleop.hand")
        self._check_side()
        check_robot_side(self.side)
        robot_hand = configured_hand_kind()
        if robot_hand is not None and self.hand != robot_hand:
            raise TeleopConfigError(
                f"--teleop.hand={self.hand!r} retargets to another hand than the robot's "
                f"--robot.hand_kind={robot_hand!r}; give both the same hand"
            )
        ws_min, ws_max = self.safety.workspace_min, self.safety.workspace_max
        if len(ws_min) != 3 or len(ws_max) != 3 or any(lo >= hi for lo, hi in zip(ws_min, ws_max)):
            raise TeleopConfigError("--teleop.safety.workspace_min/max need 3 values each, min below max on every axis")
        if len(self.home_tcp) != 7 or sum(v * v for v in self.home_tcp[3:]) < 1e-12:
            raise TeleopConfigError("--teleop.home_tcp needs 7 values: x, y, z, qw, qx, qy, qz (a non-zero quaternion)")
        if not 0 < self.safety.smoothing_alpha <= 1:
            raise TeleopConfigError("--teleop.safety.smoothing_alpha must be in (0, 1]")
        if not 0 < self.safety.hold_after_s <= self.safety.stop_after_s:
            raise TeleopConfigError("--teleop.safety.hold_after_s must be positive and at most stop_after_s")
        from .artifact import check_retargeter_source  # lazy: keeps plugin discovery light

        check_retargeter_source(self)

    @property
    def hand_name(self) -> str:
        """The hand model to load: `hand` for this `side` (a built-in right hand's left model on the left)."""
        from lerobot_anydexrt.hands import hand_for_side

        return hand_for_side(self.hand, self.side, "--teleop.side")

    def _check_side(self) -> None:
        """The side, the hand's side and a given artifact's side agree (read from files, before any folder)."""
        from lerobot_anydexrt.errors import ArtifactError
        from lerobot_anydexrt.hands import hand_for_side
        from lerobot_anydexrt.retarget.artifact import manifest_side, read_manifest
        from lerobot_anydexrt.sides import check_same_side

        hand_for_side(self.hand, self.side, "--teleop.side")  # a hand of the other side is a SideError
        if self.artifact is not None:
            try:
                trained_for = manifest_side(read_manifest(self.artifact))
            except (ArtifactError, KeyError, TypeError, AttributeError):
                return  # a missing or damaged artifact is reported when it is loaded
            check_same_side({"--teleop.side": self.side, f"the artifact {self.artifact}": trained_for})
