"""Feature keys of the `anydexrt_flexiv_wuji` robot: the one place both the robot and the teleoperator read.

LeRobot turns every `float` feature into one slot of the `action` / `observation.state` vectors, so all
keys here are flat `name -> float`. The names follow LeRobot's conventions so that its own scripts keep
them: `lerobot-rollout` builds a policy's state and action from the robot keys ending in `.pos` / `.vel`
only, and `lerobot-record` writes every float key, so

- `observation.state` (`observation_keys(hand)`) holds only the robot's own measured state, all `.pos`:
  `arm.joint{1..7}.pos` (rad), `ee.{x,y,z,qw,qx,qy,qz}.pos` (TCP pose in the arm base frame, metres, unit
  quaternion w-first as the Flexiv RDK orders a pose; LeRobot's `ee.*` end-effector naming) and
  `hand.<joint>.pos` (rad, one per actuated joint of the hand model, in `hand.joint_names` order);
- `action` (`action_keys(hand)` first, then `operator_keys()`) holds the robot command, `ee.*.pos` (TCP
  target) and `hand.<joint>.pos` (joint targets), followed by the raw operator data that produced it:
  `glove.<finger>.{x,y,z}` (the five human fingertips, metres, operator wrist frame, `FINGERS` order),
  `tracker.{x,y,z,qw,qx,qy,qz}` (the raw wrist tracker pose) and `glove.palm_m` (the operator's palm
  length the size match used, metres; 0: none).

The operator data sit in `action` because `lerobot-record` writes nothing but `action`,
`observation.state` and camera images from a robot's features, and `action` is the one a policy does not
read: `lerobot-rollout` drops the non-`.pos` action keys, and a policy trained on the whole vector maps its
first `len(action_keys(hand))` outputs, the command, to the robot. Each row holds the operator frame that
produced that row's command (no shift) for `anydexrt reretarget`.

Quaternions are kept in one hemisphere along a session (`pose.Hemisphere`): consecutive frames never
flip sign, so a policy's regression target does not jump by 2 for the same orientation.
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
    """TCP pose keys `ee.{x,y,z,qw,qx,qy,qz}.pos` (Flexiv order): the target in actions, measured in observations."""
    return [f"ee.{axis}.pos" for axis in POSE_AXES]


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


def operator_keys() -> list[str]:
    """The raw operator data recorded after the command in every action (none ends in `.pos` / `.vel`)."""
    return glove_keys() + tracker_keys() + [PALM_KEY]


def action_keys(hand: HasJointNames) -> list[str]:
    """Every key `send_action` needs: arm TCP target, then hand joint targets."""
    return arm_action_keys() + hand_action_keys(hand)


def observation_keys(hand: HasJointNames) -> list[str]:
    """Every float key `get_observation` returns (cameras come on top)."""
    return arm_joint_keys() + arm_action_keys() + hand_action_keys(hand)


def action_features(hand: HasJointNames) -> dict[str, type]:
    """The recorded action: `action_keys` (the command), then `operator_keys`, as a LeRobot feature dict."""
    return dict.fromkeys(action_keys(hand) + operator_keys(), float)


def observation_features(hand: HasJointNames) -> dict[str, type]:
    """`observation_keys` as a LeRobot feature dict (without cameras)."""
    return dict.fromkeys(observation_keys(hand), float)
