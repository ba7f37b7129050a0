"""A parametric human hand: anthropometric segment lengths, a metacarpal layout, batched forward kinematics.

The simulated operator, its anchors, pinch poses and the simulated glove all move this one model, so the
human data the project generates has a known true pose. Lengths are Buchholz (1992) fractions of the hand
length (wrist joint centre to the tip of the straight middle finger); ranges are clinical active
ranges of motion. Axes are the shared wrist frame (`lerobot_anydexrt.frames`): x palmar, y toward the
thumb, z toward the middle finger; metres.

Joint angles are arrays `q (..., 5, 4)` (digits in `FINGERS` order, `JOINTS` per digit) or flat
`(..., 20)` in `JOINT_NAMES` order. Per digit, column 0 is the lateral joint and columns 1-3 the flexion
chain, so anchors and synergies index fingers and thumb alike:
- finger: MCP abduction (positive toward the thumb, +y), MCP flexion, PIP flexion, DIP flexion;
- thumb: CMC flexion (in the palm plane, positive across the palm toward the little finger), CMC palmar
  abduction (away from the palm, +x), MP flexion, IP flexion.
Flexion is positive toward the palm; zero is the straight, flat hand.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from lerobot_anydexrt.frames import FINGERS

JOINTS: dict[str, tuple[str, str, str, str]] = {
    "thumb": ("cmc_flexion", "cmc_abduction", "mp_flexion", "ip_flexion"),
    **{f: ("mcp_abduction", "mcp_flexion", "pip_flexion", "dip_flexion") for f in FINGERS[1:]},
}
JOINT_NAMES: tuple[str, ...] = tuple(f"{f}_{j}" for f in FINGERS for j in JOINTS[f])
N_DIGITS, N_DIGIT_JOINTS = 5, 4

# Wrist joint centre to the straight middle fingertip at scale 1 (mean of adult men and women).
HAND_LENGTH_M = 0.18

# Buchholz (1992): (metacarpal, proximal, middle, distal) as fractions of hand length; the thumb has no
# middle phalanx.
SEGMENT_FRACTIONS = np.array(
    [
        [0.251, 0.196, 0.0, 0.158],
        [0.374, 0.265, 0.143, 0.097],
        [0.373, 0.277, 0.170, 0.108],
        [0.336, 0.259, 0.165, 0.107],
        [0.295, 0.206, 0.117, 0.093],
    ]
)

# Where each digit starts (thumb CMC; finger CMC, the metacarpal base), fractions of hand length. The
# middle finger's base makes its straight tip land exactly one hand length from the wrist; the ulnar
# bases sit further distal and palmar (the hamate and the transverse palmar arch).
_BASE_FRACTIONS = np.array(
    [
        [0.09, 0.12, 0.13],
        [0.0, 0.055, 0.088],
        [0.0, 0.0, 1.0 - SEGMENT_FRACTIONS[2].sum()],
        [0.005, -0.045, 0.085],
        [0.02, -0.085, 0.125],
    ]
)
# Metacarpal direction per finger (index..little): fan angle toward the thumb and palmar tilt, degrees.
_METACARPAL_FAN_DEG = np.array([5.0, 0.0, -6.0, -12.0])
_METACARPAL_ARCH_DEG = np.array([1.5, 0.0, 2.5, 6.0])
# Straight finger direction at zero abduction (the resting fan), degrees toward the thumb.
_FINGER_FAN_DEG = np.array([4.0, 0.0, -6.0, -11.0])
# Flexion axes lean so that curling fingers converge toward the palm's centre (degrees; positive moves a
# flexing index tip away from the thumb).
_FINGER_CONVERGENCE_DEG = np.array([6.0, 0.0, -10.0, -12.0])
# The thumb at rest: metacarpal direction (toward the thumb from the middle finger's axis, palmar
# tilt) and how far its pad is turned from the palm normal toward the fingers (pronation).
_THUMB_FAN_DEG, _THUMB_TILT_DEG, _THUMB_PRONATION_DEG = 35.0, 10.0, 60.0

# Active ranges of motion (degrees), `JOINTS` columns. MCP hyperextension is kept small.
_FINGER_RANGE_DEG = np.array([[-20.0, 20.0], [-20.0, 90.0], [0.0, 100.0], [0.0, 80.0]])
_THUMB_RANGE_DEG = np.array([[-15.0, 50.0], [0.0, 60.0], [-10.0, 55.0], [-10.0, 80.0]])
DEFAULT_RANGES_RAD = np.deg2rad(np.stack([_THUMB_RANGE_DEG] + [_FINGER_RANGE_DEG] * 4))  # (5, 4, 2)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def axis_rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) about unit axes (..., 3) by angles (...) (Rodrigues, broadcasting)."""
    axis = np.asarray(axis, dtype=np.float64)
    angle = np.asarray(angle, dtype=np.float64)[..., None, None]
    x, y, z = np.moveaxis(axis, -1, 0)
    zero = np.zeros_like(x)
    k = np.stack([zero, -z, y, z, zero, -x, -y, x, zero], axis=-1).reshape(*axis.shape[:-1], 3, 3)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _frame(distal: np.ndarray, palmar_hint: np.ndarray) -> np.ndarray:
    """Columns (x palmar, y = z cross x, z distal) from a distal direction and an approximate palmar one."""
    z = _unit(distal)
    x = _unit(palmar_hint - (palmar_hint @ z) * z)
    return np.stack([x, np.cross(z, x), z], axis=-1)


def _direction(fan_deg: np.ndarray, tilt_deg: np.ndarray) -> np.ndarray:
    fan, tilt = np.deg2rad(fan_deg), np.deg2rad(tilt_deg)
    return np.stack([np.sin(tilt), np.cos(tilt) * np.sin(fan), np.cos(tilt) * np.cos(fan)], axis=-1)


def as_digit_joints(q: np.ndarray) -> np.ndarray:
    """Joint angles as (..., 5, 4), accepting the flat (..., 20) layout of `JOINT_NAMES` too."""
    q = np.asarray(q, dtype=np.float64)
    if q.shape[-2:] == (N_DIGITS, N_DIGIT_JOINTS):
        return q
    if q.shape[-1:] == (N_DIGITS * N_DIGIT_JOINTS,):
        return q.reshape(*q.shape[:-1], N_DIGITS, N_DIGIT_JOINTS)
    raise ValueError(f"joint angles must have shape (..., 5, 4) or (..., 20), got {q.shape}")


@dataclass(frozen=True)
class ChainState:
    """One evaluation of the kinematic chain: `keypoints (..., 21, 3)`; `pads (..., 5, 3)`, each digit's
    distal pad normal (palmar side of its distal segment); `joint_axes`, `joint_origins (..., 5, 4, 3)`,
    each joint's world axis and a point on it. A tip moves by axis x (tip - origin) per radian of a
    joint proximal to it, and a pad normal by axis x pad."""

    keypoints: np.ndarray
    pads: np.ndarray
    joint_axes: np.ndarray
    joint_origins: np.ndarray


@dataclass(frozen=True)
class HandSkeleton:
    """One hand's geometry and ranges; `forward` maps joint angles to the 21 MediaPipe keypoints.

    `base_positions (5, 3)`: thumb CMC and finger MCP joints; `base_rotations (5, 3, 3)`: each digit's
    zero-pose frame (columns x palmar, y, z distal); `joint_axes (5, 4, 3)`: each joint's axis in the
    frame it moves (the first two in the base frame, applied in order; the others in their segment's
    frame); `segment_lengths (5, 3)`: the three moving segments (thumb metacarpal, proximal, distal;
    finger proximal, middle, distal); `lower`, `upper (5, 4)`: joint ranges, radians.
    """

    hand_length: float
    base_positions: np.ndarray
    base_rotations: np.ndarray
    joint_axes: np.ndarray
    segment_lengths: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @classmethod
    def from_anthropometry(
        cls,
        scale: float = 1.0,
        segment_factors: np.ndarray | None = None,
        ranges: np.ndarray | None = None,
    ) -> HandSkeleton:
        """An average hand scaled by `scale`, with optional per-segment length factors (5, 4) on
        `SEGMENT_FRACTIONS` and joint ranges (5, 4, 2) in radians."""
        if not 0.5 <= scale <= 2.0:
            raise ValueError(f"hand scale {scale} is outside 0.5..2")
        length = HAND_LENGTH_M * scale
        factors = np.ones((N_DIGITS, 4)) if segment_factors is None else np.asarray(segment_factors, float)
        seg = SEGMENT_FRACTIONS * factors * length
        ranges = DEFAULT_RANGES_RAD if ranges is None else np.asarray(ranges, dtype=np.float64)

        palm_normal = np.array([1.0, 0.0, 0.0])
        meta_dir = _direction(_METACARPAL_FAN_DEG, _METACARPAL_ARCH_DEG)
        bases = _BASE_FRACTIONS * length
        bases[1:] += seg[1:, :1] * meta_dir
        finger_frames = [_frame(d, palm_normal) for d in _direction(_FINGER_FAN_DEG, np.zeros(4))]
        # Finger joints: abduction about -x (positive toward +y), then three flexions about y (toward
        # +x), leaning by the convergence angle.
        lean = np.deg2rad(_FINGER_CONVERGENCE_DEG)
        flexion_axes = np.stack([np.sin(lean), np.cos(lean), np.zeros(4)], axis=-1)
        abduction_axes = np.broadcast_to([-1.0, 0.0, 0.0], (4, 3))
        finger_axes = np.stack([abduction_axes, *[flexion_axes] * 3], axis=1)

        thumb_dir = _direction(np.array(_THUMB_FAN_DEG), np.array(_THUMB_TILT_DEG))
        pronation = np.deg2rad(_THUMB_PRONATION_DEG)
        thumb_frame = _frame(thumb_dir, np.array([np.cos(pronation), -np.sin(pronation), 0.0]))
        # Thumb CMC joints act about wrist-fixed axes (the palm normal, then the axis that lifts the
        # metacarpal off the palm), written in the thumb's own frame.
        flexion_axis = palm_normal
        abduction_axis = _unit(np.cross(thumb_dir, palm_normal))
        thumb_axes = np.stack([thumb_frame.T @ flexion_axis, thumb_frame.T @ abduction_axis, *[[0.0, 1.0, 0.0]] * 2])

        return cls(
            hand_length=length,
            base_positions=bases,
            base_rotations=np.stack([thumb_frame, *finger_frames]),
            joint_axes=np.concatenate([thumb_axes[None], finger_axes]),
            segment_lengths=np.concatenate([seg[:1, [0, 1, 3]], seg[1:, 1:]]),
            lower=ranges[..., 0].copy(),
            upper=ranges[..., 1].copy(),
        )

    def varied(self, rng: np.random.Generator, length_sd: float, base_sd_m: float = 0.0) -> HandSkeleton:
        """This skeleton with every segment length scaled by N(1, length_sd) and joint bases moved by
        N(0, base_sd_m) per axis: one person's deviation from the average, or a glove's wrong model."""
        lengths = self.segment_lengths * rng.normal(1.0, length_sd, self.segment_lengths.shape).clip(0.8, 1.2)
        bases = self.base_positions + rng.normal(0.0, base_sd_m, self.base_positions.shape)
        return dataclasses.replace(self, segment_lengths=lengths, base_positions=bases)

    def scaled(self, factor: float) -> HandSkeleton:
        """The same hand `factor` times larger (ranges unchanged)."""
        return dataclasses.replace(
            self,
            hand_length=self.hand_length * factor,
            base_positions=self.base_positions * factor,
            segment_lengths=self.segment_lengths * factor,
        )

    def with_ranges(self, lower: np.ndarray, upper: np.ndarray) -> HandSkeleton:
        return dataclasses.replace(self, lower=np.asarray(lower, float), upper=np.asarray(upper, float))

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Joint angles (..., 5, 4) limited to this hand's ranges."""
        return np.clip(as_digit_joints(q), self.lower, self.upper)

    def forward(self, q: np.ndarray) -> np.ndarray:
        """MediaPipe keypoints (..., 21, 3) in the wrist frame for joint angles (..., 5, 4) or (..., 20)."""
        return self.chain(q).keypoints

    def chain(self, q: np.ndarray) -> ChainState:
        """Keypoints plus what contact geometry and Jacobians need (see `ChainState`)."""
        q = as_digit_joints(q)
        base = np.broadcast_to(self.base_rotations, (*q.shape[:-1], 3, 3))
        first = base @ axis_rotations(self.joint_axes[:, 0], q[..., 0])
        rot = first @ axis_rotations(self.joint_axes[:, 1], q[..., 1])
        axes = [base @ self.joint_axes[:, 0, :, None], first @ self.joint_axes[:, 1, :, None]]
        points = [np.broadcast_to(self.base_positions, rot.shape[:-1])]
        for segment in range(3):
            if segment:
                axes.append(rot @ self.joint_axes[:, segment + 1, :, None])
                rot = rot @ axis_rotations(self.joint_axes[:, segment + 1], q[..., segment + 1])
            points.append(points[-1] + rot[..., :, 2] * self.segment_lengths[:, segment, None])
        digits = np.stack(points, axis=-2)  # (..., 5, 4, 3): base, two joints, tip
        wrist = np.zeros((*digits.shape[:-3], 1, 3))
        return ChainState(
            keypoints=np.concatenate([wrist, digits.reshape(*digits.shape[:-3], 20, 3)], axis=-2),
            pads=rot[..., :, 0],
            joint_axes=np.stack(axes, axis=-3)[..., 0],
            joint_origins=digits[..., [0, 0, 1, 2], :],
        )

    def neutral_q(self) -> np.ndarray:
        """The flat hand (all joints zero), clipped into range."""
        return self.clip(np.zeros((N_DIGITS, N_DIGIT_JOINTS)))
