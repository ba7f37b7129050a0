"""Settings of the `anydexrt_flexiv_wuji` robot (`--robot.type=anydexrt_flexiv_wuji --robot.<field>=...`).

The defaults run without hardware (mock arm, mock Wuji hand) and are conservative where they touch a
real robot: slow TCP velocity limits, a workspace box inside a Rizon 4's reach, the hand disabled on
disconnect.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field

from lerobot.cameras import CameraConfig
from lerobot.robots.config import RobotConfig

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.robots.anydexrt_flexiv_wuji.sim_camera import SIM_CAMERA_KEY

ARM_BACKENDS = ("mock", "flexiv")
HAND_BACKENDS = ("mock", "wuji", "can", "can_sim")
CAN_MAX_NODE_ID = 127
# The robot config built last in this process (while it lives; one- or two-handed): the teleoperator's
# config checks its hand and side against it, so a mismatch is found while LeRobot parses the command line
# (the robot's config comes first), before any dataset folder or retargeter exists.
_latest_config: weakref.ref | None = None


def remember_robot_config(config: RobotConfig) -> None:
    """Make `config` (with `hand_kind` and `side` attributes) the one `configured_hand_kind` / `_side` read."""
    global _latest_config
    _latest_config = weakref.ref(config)


def _configured(attribute: str) -> str | None:
    config = _latest_config() if _latest_config is not None else None
    return getattr(config, attribute) if config is not None else None


def configured_hand_kind() -> str | None:
    """The `hand_kind` of the robot config built last; None when none is alive or its hands differ."""
    return _configured("hand_kind")


def configured_side() -> str | None:
    """The `side` (right, left or both) of the robot config built last, None when none is alive."""
    return _configured("side")


def _check_positive(**values: float) -> None:
    for name, value in values.items():
        if not value > 0:
            raise AnyDexRTError(f"{name} must be positive (got {value}); set --robot.{name} to a positive number.")


@RobotConfig.register_subclass("anydexrt_flexiv_wuji")
@dataclass
class AnyDexRTFlexivWujiConfig(RobotConfig):
    # Backends: `mock` simulates in-process; `flexiv` needs the `flexiv` extra, `wuji` the `wuji` extra,
    # `can` drives the hand's CANopen-style joint registers over python-can (see docs/can-protocol.md);
    # `can_sim` drives a simulated CAN hand started in the same process over the same protocol.
    arm: str = "mock"
    hand: str = "mock"
    # Which hand model (and so which joint keys): one of the built-in hands or a hand spec path.
    hand_kind: str = "wuji"
    # Which hand this is: right or left (a built-in hand's left model, e.g. `wuji_left`).
    side: str = "right"

    # Flexiv Rizon (RDK 1.9.x): serial number such as "Rizon4-123456".
    robot_sn: str = ""
    # How long to wait for the arm to become operational / for the F/T sensor zeroing to finish.
    operational_timeout_s: float = 30.0
    clear_fault_timeout_s: int = 30

    # Wuji hand over USB: serial number (None: the only connected hand) and the SDK's low-pass cutoff.
    wuji_serial: str | None = None
    wuji_filter_cutoff_hz: float = 5.0

    # CAN hand: python-can interface (`socketcan`, `pcan`, `virtual`, ...), channel, bitrate, one node id
    # per actuated joint in hand-model order (empty: 1, 2, ... D), and the per-request answer timeout.
    can_interface: str = "socketcan"
    can_channel: str = "can0"
    can_bitrate: int = 1_000_000
    can_node_ids: list[int] = field(default_factory=list)
    can_timeout_s: float = 0.05
    # A lost CAN reply is asked for again this many times before it is a fault (0: the first loss is one).
    can_retries: int = 2

    # TCP command limits, applied by the robot before anything is sent (and passed to the Flexiv motion
    # generator): velocity relative to the previous command, and an axis-aligned workspace box (metres,
    # arm base frame). A step longer than `max_step_dt_s` (a stalled loop) is limited as if it were that long.
    max_tcp_linear_vel: float = 0.25
    max_tcp_angular_vel: float = 1.0
    max_tcp_linear_acc: float = 2.0
    max_tcp_angular_acc: float = 5.0
    workspace_min: list[float] = field(default_factory=lambda: [0.25, -0.50, 0.05])
    workspace_max: list[float] = field(default_factory=lambda: [0.80, 0.50, 0.80])
    max_step_dt_s: float = 0.1
    # Hand joint velocity limit (rad/s) relative to the previous command, whoever sends the action
    # (teleop, replay, a policy); above the teleoperator's own 5 rad/s, so it only catches what bypasses it.
    max_hand_joint_vel: float = 8.0
    # LeRobot's per-step cap on hand joint targets around the measured positions (rad): one number for
    # all joints or a dict keyed by hand action key; None: only the joint limits apply.
    max_relative_target: float | dict[str, float] | None = None

    # Mock backends: the arm's start pose [x, y, z, qw, qx, qy, qz] (tool pointing down) and the hand's
    # first-order response time.
    mock_home_tcp: list[float] = field(default_factory=lambda: [0.55, 0.0, 0.35, 0.0, 0.0, 1.0, 0.0])
    mock_hand_time_constant_s: float = 0.05

    cameras: dict[str, CameraConfig] = field(default_factory=dict)
    # A camera `sim` that renders the measured state as bars (sim_camera.py): lets image-based LeRobot
    # policies train on datasets recorded without a real camera. Height x width in pixels.
    sim_camera: bool = False
    sim_camera_height: int = 48
    sim_camera_width: int = 64
    # While connected, ask the OS for prompt wake-ups of the control loop (wakeups.py): LeRobot's loop
    # loses every microsecond its sleep overshoots.
    prompt_wakeups: bool = True
    # Disable the hand's joints on a normal disconnect (they are always disabled after a fault).
    disable_torque_on_disconnect: bool = True

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.arm not in ARM_BACKENDS:
            raise AnyDexRTError(
                f"Unknown arm backend {self.arm!r}; set --robot.arm to one of {', '.join(ARM_BACKENDS)}."
            )
        if self.hand not in HAND_BACKENDS:
            raise AnyDexRTError(
                f"Unknown hand backend {self.hand!r}; set --robot.hand to one of {', '.join(HAND_BACKENDS)}."
            )
        from lerobot_anydexrt.hands import check_hand_choice

        check_hand_choice(self.hand_kind, "--robot.hand_kind")
        if self.arm == "flexiv" and not self.robot_sn:
            raise AnyDexRTError("The flexiv arm needs its serial number; set --robot.robot_sn (e.g. Rizon4-123456).")
        if self.hand == "wuji" and self.hand_model_name not in ("wuji", "wuji_left"):
            raise AnyDexRTError(
                f"The wuji hand backend drives only the Wuji hand, not {self.hand_kind!r}; "
                "set --robot.hand_kind=wuji or use --robot.hand=mock|can."
            )
        for name in ("workspace_min", "workspace_max"):
            if len(getattr(self, name)) != 3:
                raise AnyDexRTError(f"{name} must hold 3 numbers (x, y, z in metres); fix --robot.{name}.")
        if any(lo >= hi for lo, hi in zip(self.workspace_min, self.workspace_max, strict=True)):
            raise AnyDexRTError("workspace_min must be below workspace_max on every axis; fix the workspace box.")
        if len(self.mock_home_tcp) != 7:
            raise AnyDexRTError(
                "mock_home_tcp must hold 7 numbers [x, y, z, qw, qx, qy, qz]; fix --robot.mock_home_tcp."
            )
        if any(not 1 <= node <= CAN_MAX_NODE_ID for node in self.can_node_ids) or len(set(self.can_node_ids)) != len(
            self.can_node_ids
        ):
            raise AnyDexRTError(
                f"can_node_ids must be distinct CANopen node ids in 1..{CAN_MAX_NODE_ID}; fix --robot.can_node_ids."
            )
        if not 0 <= self.can_retries <= 10:
            raise AnyDexRTError(f"can_retries must be 0..10 (got {self.can_retries}); fix --robot.can_retries.")
        if not (8 <= self.sim_camera_height <= 1024 and 8 <= self.sim_camera_width <= 1024):
            raise AnyDexRTError(
                "sim_camera_height and sim_camera_width must be 8..1024 pixels; fix --robot.sim_camera_*."
            )
        if self.sim_camera and SIM_CAMERA_KEY in self.cameras:
            raise AnyDexRTError(
                f"--robot.sim_camera=true adds a camera named {SIM_CAMERA_KEY!r}; rename the configured camera "
                f"{SIM_CAMERA_KEY!r}."
            )
        _check_positive(
            max_tcp_linear_vel=self.max_tcp_linear_vel,
            max_hand_joint_vel=self.max_hand_joint_vel,
            max_tcp_angular_vel=self.max_tcp_angular_vel,
            max_tcp_linear_acc=self.max_tcp_linear_acc,
            max_tcp_angular_acc=self.max_tcp_angular_acc,
            max_step_dt_s=self.max_step_dt_s,
            can_timeout_s=self.can_timeout_s,
            can_bitrate=self.can_bitrate,
            operational_timeout_s=self.operational_timeout_s,
            wuji_filter_cutoff_hz=self.wuji_filter_cutoff_hz,
            mock_hand_time_constant_s=self.mock_hand_time_constant_s,
        )
        remember_robot_config(self)

    @property
    def hand_model_name(self) -> str:
        """The hand model to load: `hand_kind` for this `side` (a built-in right hand's left model on the left)."""
        from lerobot_anydexrt.hands import hand_for_side

        return hand_for_side(self.hand_kind, self.side, "--robot.side")
