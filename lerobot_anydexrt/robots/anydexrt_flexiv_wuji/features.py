"""Feature keys of the `anydexrt_flexiv_wuji` robot: the one place both the robot and the teleoperator read.

LeRobot turns every `float` feature into one slot of the `action` / `observation.state` vectors, so all
keys here are flat `name -> float`. The contract with the `anydexrt_manus` teleoperator:

- Actions: `get_action()` returns every key of `action_keys(hand)`:
  `arm.tcp.{x,y,z,qw,qx,qy,qz}` (TCP target in the arm base frame, metres, unit quaternion w-first as
  the Flexiv RDK orders a pose) and `hand.<joint>.pos` (radians, one per actuated joint of the hand
  model, in `hand.joint_names` order).
- Raw operator data: `get_action()` also returns every key of `echo_keys()`:
  `glove.<finger>.{x,y,z}` (the five human fingertips, metres, operator wrist frame, `FINGERS` order)
  and `tracker.{x,y,z,qw,qx,qy,qz}` (the wrist tracker pose, metres, w-first quaternion), and
  `glove.palm_m` (the operator's palm length the size match used, metres; 0: none). The stock
  record loop passes the whole teleop action to `robot.send_action` but stores only
  `robot.action_features` as `action`, so the robot keeps these values and returns them from the next
  `get_observation()`; they are recorded as `observation.state` slots and survive `lerobot-record`.
  Because the loop reads the observation before it asks for the action, the echo in frame `t` is the
  operator data that produced the action of frame `t - 1` (shift by one to re-retarget a dataset).
- Observations: `observation_keys(hand)`: `arm.joint{1..7}.pos` (rad), `arm.tcp.*` (measured pose),
  `hand.<joint>.pos` (measured, rad), then the echo keys.
"""

from __future__ import annotations

from typing import Protocol

from lerobot_anydexrt.frames import FINGERS

ARM_DOF = 7
POSE_AXES: tuple[str, ...] = ("x", "y", "z", "qw", "qx", "qy", "qz")
XYZ: tuple[str, ...] = ("x", "y", "z")


class HasJointNames(Protocol):
    """The part of a `HandModel` the keys depend on."""

    joint_names: list[str]


def hand_action_keys(hand: HasJointNames) -> list[str]:
    """`hand.<joint>.pos` for each actuated joint, in the hand model's joint order."""
    return [f"hand.{name}.pos" for name in hand.joint_names]


def arm_action_keys() -> list[str]:
    """The TCP target pose `arm.tcp.{x,y,z,qw,qx,qy,qz}` (Flexiv pose order)."""
    return [f"arm.tcp.{axis}" for axis in POSE_AXES]


def arm_joint_keys() -> list[str]:
    """Measured arm joint positions `arm.joint1.pos` … `arm.joint7.pos`."""
    return [f"arm.joint{i}.pos" for i in range(1, ARM_DOF + 1)]


def glove_keys() -> list[str]:
    """Raw human fingertips `glove.<finger>.{x,y,z}`, fingers in `FINGERS` order."""
    return [f"glove.{finger}.{axis}" for finger in FINGERS for axis in XYZ]


def tracker_keys() -> list[str]:
    """Raw wrist tracker pose `tracker.{x,y,z,qw,qx,qy,qz}`."""
    return [f"tracker.{axis}" for axis in POSE_AXES]


# The operator's palm length (metres) the teleoperator scaled their hand with; 0 when it did not.
PALM_KEY = "glove.palm_m"


def echo_keys() -> list[str]:
    """Operator data the teleoperator sends beside the action and the robot records as observations."""
    return glove_keys() + tracker_keys() + [PALM_KEY]


def action_keys(hand: HasJointNames) -> list[str]:
    """Every key `send_action` needs: arm TCP target, then hand joint targets."""
    return arm_action_keys() + hand_action_keys(hand)


def observation_keys(hand: HasJointNames) -> list[str]:
    """Every float key `get_observation` returns (cameras come on top)."""
    return arm_joint_keys() + arm_action_keys() + hand_action_keys(hand) + echo_keys()


def action_features(hand: HasJointNames) -> dict[str, type]:
    """`action_keys` as a LeRobot feature dict."""
    return dict.fromkeys(action_keys(hand), float)


def observation_features(hand: HasJointNames) -> dict[str, type]:
    """`observation_keys` as a LeRobot feature dict (without cameras)."""
    return dict.fromkeys(observation_keys(hand), float)
