"""Training of the fingertip mapper f_m and the contact classifier f_c (paper §3, appendix B).

Length is counted in resampled human points, not passes over a recording: each epoch draws
`points_per_epoch` human fingertips per finger (each finger independently, with replacement) in batches
of `batch_size`, so the schedule is the same whatever the recording's length (a few passes over a short
recording are too few steps: docs/decisions.md).

Each step evaluates the mapper once on [samples, perturbed samples, anchors] of all fingers (one batched
call), finds the nearest robot sample of every mapped point with one kd-tree query per finger, and sums
the enabled loss terms without weights. The contact classifier takes `contact_steps_per_step` BCE steps
on its own data beside every mapper step (the two networks are independent, as the paper notes), on
augmented batches (`contact_augmentation`) with the positive class weighted up to the negative one
(pinches are rare in a recording: unweighted, the classifier never fires).

Determinism: all randomness comes from one seeded `torch.Generator` (batches, partners, perturbations)
and one for initialisation; nothing reads global RNG state.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn
from tqdm.auto import tqdm

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands.tables import sample_table
from lerobot_anydexrt.human.hand_size import operator_palm_length
from lerobot_anydexrt.retarget import losses
from lerobot_anydexrt.retarget.contact_augmentation import augment_pinch_batch, widen_pinches
from lerobot_anydexrt.retarget.glove_alignment import glove_rotation
from lerobot_anydexrt.retarget.mlp import ContactClassifier, FingertipMapper
from lerobot_anydexrt.retarget.normalization import Normalizer
from lerobot_anydexrt.retarget.robot_anchors import anchor_pairs
from lerobot_anydexrt.retarget.simulated_guidance import simulated_contact_data

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.human.anchors import AnchorSet
    from lerobot_anydexrt.human.data import HumanData

# Loss terms of the mapper that `TrainConfig.ablate` can switch off (the paper's Table 3).
LOSS_TERMS: tuple[str, ...] = ("chamfer", "distance", "motion", "anchor")


def _check_positive(owner: object, names: tuple[str, ...]) -> None:
    for name in names:
        if int(getattr(owner, name)) < 1:
            raise AnyDexRTError(f"Training setting {name} must be a positive integer, got {getattr(owner, name)}.")


@dataclass(frozen=True)
class TrainingConstants:
    """The method's tuned internals: chosen on validation operators (docs/decisions.md), not per-run settings."""

    # Adam's rate for the mapper and the classifier, decayed (cosine) to lr * lr_final_ratio over the run.
    lr: float = 2e-3
    lr_final_ratio: float = 0.05
    anchor_batch: int = 32
    # Rows per all-pairs group of the distance loss (group - 1 random partners per sample).
    distance_group: int = 64
    # Length range (metres) of the random perturbation of each sample for the motion loss.
    motion_step_m: tuple[float, float] = (0.001, 0.01)
    # Std of the Gaussian noise added to each human sample at every step, as a fraction of the finger's half
    # range: trained on the cloud's neighbourhood, the map extrapolates to another operator's tips alike per seed.
    input_jitter: float = 0.12
    robot_sampler: str = "human_like"
    # Fraction of each joint's range left out at both ends of the mapper's robot samples (`sample_joints`): the
    # operator's calibrated extremes map inside the robot's reach, so a wider pose later is still followed.
    robot_headroom: float = 0.1
    # Large batches, so the classifier's boundary (and the frames the pinch snap fires on) does not move with the seed.
    contact_batch: int = 1024
    contact_steps_per_step: int = 4
    # The classifier kept is a moving average of its weights with a time constant of this fraction of its
    # steps (0: the last step's): the last iterate carries the noise of its last batches.
    contact_average: float = 0.125
    # Weight of the hand-frame direction term (`losses.global_motion`, the glove's turn estimated from the
    # anchors taken out) beside the local-frame motion term.
    global_motion_weight: float = 0.5
    # The thumb's hand-frame term counts this many times another finger's: a robot thumb's tip frame turns
    # against the human's on many hands (its kinematics differ most), where the local term alone turns its motion.
    global_motion_thumb_factor: float = 3.0
    # Weight of the mapper's pinch term (GeoRT's L_pinch on the labelled contact data): squared mapped
    # robot thumb-finger distance, in cm^2, on pairs labelled pinching; 0 switches it off.
    pinch_weight: float = 0.0
    # Augmentation of the classifier's batches (`contact_augmentation`): shift (metres per axis) and
    # scale (fraction) of each pair; the thumb-finger vector is always turned to a random direction.
    contact_shift_m: float = 0.03
    contact_scale: float = 0.15
    # Pinching pairs copied with the finger up to this far (metres) further from the thumb
    # (`contact_augmentation.widen_pinches`): other operators' gloves read pinches wider.
    contact_widen_m: float = 0.015

    def __post_init__(self) -> None:
        object.__setattr__(self, "motion_step_m", tuple(float(v) for v in self.motion_step_m))
        _check_positive(self, ("anchor_batch", "distance_group", "contact_batch", "contact_steps_per_step"))
        if self.distance_group < 2:
            raise AnyDexRTError(f"distance_group must be at least 2 rows, got {self.distance_group}.")
        if not self.lr > 0 or not 0 < self.lr_final_ratio <= 1:
            raise AnyDexRTError(
                f"The learning rate must be positive and lr_final_ratio in (0, 1], got {self.lr} and "
                f"{self.lr_final_ratio}."
            )
        if not self.global_motion_weight >= 0:
            raise AnyDexRTError(f"global_motion_weight must be >= 0 (0: off), got {self.global_motion_weight}.")
        if not self.global_motion_thumb_factor > 0:
            raise AnyDexRTError(
                f"global_motion_thumb_factor must be > 0 (1: as the fingers), got {self.global_motion_thumb_factor}."
            )
        if not 0 <= self.robot_headroom < 0.5:
            raise AnyDexRTError(
                f"robot_headroom is a fraction of each joint's range in [0, 0.5), got {self.robot_headroom}."
            )
        if not 0 <= self.input_jitter < 1:
            raise AnyDexRTError(
                f"input_jitter is a fraction of the finger's half range in [0, 1), got {self.input_jitter}."
            )
        if not 0 <= self.contact_average <= 1:
            raise AnyDexRTError(
                f"contact_average is a fraction of the classifier's steps in [0, 1], got {self.contact_average}."
            )
        if not (self.contact_shift_m >= 0 and 0 <= self.contact_scale < 1 and self.contact_widen_m >= 0):
            raise AnyDexRTError(
                f"contact_shift_m and contact_widen_m must be >= 0 and contact_scale in [0, 1), got "
                f"{self.contact_shift_m}, {self.contact_widen_m} and {self.contact_scale}."
            )
        lo, hi = self.motion_step_m
        if not 0 < lo <= hi:
            raise AnyDexRTError(
                f"motion_step_m must be (min, max) with 0 < min <= max metres, got {self.motion_step_m}."
            )


# Constants added after manifests were first written, at the values those older artifacts trained with.
_TRAINED_BEFORE = {"input_jitter": 0.0, "robot_headroom": 0.0, "global_motion_thumb_factor": 1.0}


@dataclass(frozen=True)
class TrainConfig:
    """The settings of a training run; with `constants`, everything that decides it (stored in the manifest)."""

    epochs: int = 20
    # Resampled human points per finger per epoch; steps per epoch = ceil(points / batch).
    points_per_epoch: int = 20_480
    batch_size: int = 2048
    seed: int = 0
    device: str = "cpu"
    ablate: tuple[str, ...] = ()
    full_chamfer: bool = False
    # Copies of the recording at other hand sizes (scaled about the wrist). The runtime size-matches each
    # operator instead; a fingertip-only recording, with no palm to measure, needs e.g. (0.8, ..., 1.2).
    hand_scales: tuple[float, ...] = (1.0,)
    robot_table_size: int = 100_000
    progress: bool = True
    constants: TrainingConstants = TrainingConstants()

    def __post_init__(self) -> None:
        object.__setattr__(self, "ablate", tuple(self.ablate))
        object.__setattr__(self, "hand_scales", tuple(float(v) for v in self.hand_scales))
        if not self.hand_scales or not all(v > 0 for v in self.hand_scales):
            raise AnyDexRTError(
                f"hand_scales must be positive factors (1.0 is the recording itself), got {self.hand_scales}."
            )
        unknown = sorted(set(self.ablate) - set(LOSS_TERMS))
        if unknown:
            raise AnyDexRTError(
                f"Unknown loss term(s) to ablate: {', '.join(unknown)}; choose from {', '.join(LOSS_TERMS)}."
            )
        _check_positive(self, ("epochs", "points_per_epoch", "batch_size", "robot_table_size"))
        if set(self.ablate) == set(LOSS_TERMS):
            raise AnyDexRTError("Every loss term is ablated, so there is nothing to train; keep at least one.")
        if self.full_chamfer and "chamfer" in self.ablate:
            raise AnyDexRTError(
                "full_chamfer replaces the partial Chamfer term, so it cannot be combined with ablating 'chamfer'."
            )

    @property
    def steps_per_epoch(self) -> int:
        return math.ceil(self.points_per_epoch / self.batch_size)

    @property
    def total_steps(self) -> int:
        return self.epochs * self.steps_per_epoch

    @property
    def contact_decay(self) -> float:
        """Per-step decay of the classifier's weight average (0: keep the last step's weights)."""
        window = self.constants.contact_average * self.total_steps * self.constants.contact_steps_per_step
        return 1.0 - 1.0 / window if window > 1 else 0.0

    def uses(self, term: str) -> bool:
        return term not in self.ablate

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["ablate"] = list(self.ablate)
        data["hand_scales"] = list(self.hand_scales)
        data["constants"]["motion_step_m"] = list(self.constants.motion_step_m)
        return data

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        """A manifest's settings; one written before the split keeps its constants beside the settings."""
        data = dict(data)
        names = {f.name for f in fields(TrainingConstants)}
        if "constants" in data:
            constants = _TRAINED_BEFORE | data.pop("constants")
        else:  # a flat manifest
            constants = _TRAINED_BEFORE | {k: data.pop(k) for k in names & set(data)}
        unknown = sorted((set(data) - {f.name for f in fields(cls)}) | (set(constants) - names))
        if unknown:
            raise AnyDexRTError(f"Unknown training setting(s): {', '.join(unknown)}.")
        return cls(**data, constants=TrainingConstants(**constants))


@dataclass(frozen=True)
class TrainingData:
    """Arrays the trainer consumes, in metres, finger order of the robot (F fingers).

    human_tips (N, F, 3) and human_frames (N, F, 3, 3): the operator's fingertips and local frames;
    robot_tips (M, F, 3) and robot_frames (M, F, 3, 3): the robot sample table; human_anchors[f] and
    robot_anchors[f] (K_f, 3): paired anchors of finger f (may be empty when the term is ablated);
    contact_tips (Nc, >= F, 3) with contact_labels (Nc, F - 1) in {0, 1}, or both None; glove_rotation
    (3, 3): the glove frame's estimated turn against the hand (`glove_alignment`), None for none.
    """

    fingers: tuple[str, ...]
    human_tips: np.ndarray
    human_frames: np.ndarray
    robot_tips: np.ndarray
    robot_frames: np.ndarray
    human_anchors: list[np.ndarray]
    robot_anchors: list[np.ndarray]
    contact_tips: np.ndarray | None = None
    contact_labels: np.ndarray | None = None
    glove_rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        n_f = len(self.fingers)
        if (
            self.human_tips.ndim != 3
            or self.human_tips.shape[1:] != (n_f, 3)
            or self.human_frames.shape != (*self.human_tips.shape, 3)
        ):
            raise AnyDexRTError(
                f"Human training data must be fingertips (N, {n_f}, 3) with frames (N, {n_f}, 3, 3), "
                f"got {self.human_tips.shape} and {self.human_frames.shape}."
            )
        if (
            self.robot_tips.ndim != 3
            or self.robot_tips.shape[1:] != (n_f, 3)
            or self.robot_frames.shape != (*self.robot_tips.shape, 3)
        ):
            raise AnyDexRTError(
                f"Robot samples must be (M, {n_f}, 3) with frames, got {self.robot_tips.shape} and "
                f"{self.robot_frames.shape}."
            )
        if len(self.human_anchors) != n_f or len(self.robot_anchors) != n_f:
            raise AnyDexRTError(f"Anchors are needed for each of the {n_f} robot fingers.")
        for finger, h, r in zip(self.fingers, self.human_anchors, self.robot_anchors):
            if np.shape(h) != np.shape(r) or (len(h) and np.shape(h)[1:] != (3,)):
                raise AnyDexRTError(
                    f"Human and robot anchors of the {finger} must pair up as (K, 3) arrays, got {np.shape(h)} and "
                    f"{np.shape(r)}."
                )
        if (self.contact_tips is None) != (self.contact_labels is None):
            raise AnyDexRTError("Contact training data needs both fingertips and labels.")
        if self.contact_tips is not None:
            n_c = len(self.contact_tips)
            if (
                self.contact_tips.ndim != 3
                or self.contact_tips.shape[1] < n_f
                or self.contact_labels.shape != (n_c, n_f - 1)
            ):
                raise AnyDexRTError(
                    f"Contact data must be fingertips (N, >= {n_f}, 3) with labels (N, {n_f - 1}), "
                    f"got {self.contact_tips.shape} and {self.contact_labels.shape}."
                )
            labels = np.asarray(self.contact_labels)
            if not np.all((labels == 0) | (labels == 1)):
                raise AnyDexRTError("Contact labels must be 0 (no pinch) or 1 (pinch).")


@dataclass
class TrainedRetargeter:
    """The learned parts of a retargeter: f_m, f_c and the two normalisers, with how they were trained."""

    hand_name: str
    fingers: tuple[str, ...]
    mapper: FingertipMapper
    contact: ContactClassifier | None
    human_norm: Normalizer
    robot_norm: Normalizer
    config: TrainConfig
    history: list[dict[str, float]] = field(default_factory=list)
    train_seconds: float = 0.0
    # The training operator's palm length (`human.hand_size`), None for a fingertip-only recording: the
    # runtime scales another operator's hand to it (`Retargeter.set_operator`).
    palm_length_m: float | None = None

    def map_fingertips(self, x: np.ndarray) -> np.ndarray:
        """Human fingertips (..., 5 or F, 3) in metres -> mapped robot fingertips (..., F, 3) in metres (f_m only)."""
        n_f = len(self.fingers)
        pts = np.asarray(x, dtype=np.float32)[..., :n_f, :]
        with torch.no_grad():
            y = self.mapper(torch.as_tensor(self.human_norm.normalize(pts)).to(self._device()))
        return self.robot_norm.denormalize(y.cpu().numpy().astype(np.float64))

    def contact_probability(self, x: np.ndarray) -> np.ndarray:
        """Pinch probability per thumb-finger pair (..., F - 1) for human fingertips (..., 5 or F, 3)."""
        if self.contact is None:
            raise AnyDexRTError("This retargeter was trained without contact data, so it has no contact classifier.")
        pts = np.asarray(x, dtype=np.float32)[..., : len(self.fingers), :]
        with torch.no_grad():
            p = self.contact(torch.as_tensor(self.human_norm.normalize(pts)).to(self._device()))
        return p.cpu().numpy()

    def _device(self) -> torch.device:
        return next(self.mapper.parameters()).device


def _as_tensor(a: np.ndarray, device: torch.device) -> torch.Tensor:
    return torch.as_tensor(np.ascontiguousarray(a), dtype=torch.float32, device=device)


def _normalised_anchors(anchors: list[np.ndarray], norm: Normalizer, device: torch.device) -> list[torch.Tensor]:
    """Per-finger anchors normalised with that finger's statistics."""
    return [
        _as_tensor(norm.subset([f]).normalize(np.asarray(a, np.float64).reshape(-1, 1, 3))[:, 0], device)
        for f, a in enumerate(anchors)
    ]


class _Trainer:
    """One training run: holds the tensors and draws each step's batch."""

    def __init__(self, data: TrainingData, config: TrainConfig) -> None:
        self.config = config
        self.device = torch.device(config.device)
        if self.device.type == "cuda" and not torch.cuda.is_available():
            raise AnyDexRTError("Training on 'cuda' was requested but no CUDA GPU is available; use device 'cpu'.")
        self.n_f = len(data.fingers)
        if data.contact_tips is not None and self.n_f < 2:
            raise AnyDexRTError("A contact classifier needs a thumb and at least one other finger.")
        # Scaling about the wrist keeps every local frame: the frames are repeated as they are.
        human_tips = np.concatenate([data.human_tips * s for s in config.hand_scales])
        human_frames = np.concatenate([data.human_frames] * len(config.hand_scales))
        self.human_norm = Normalizer.fit(human_tips, data.fingers)
        self.robot_norm = Normalizer.fit(data.robot_tips, data.fingers)
        # Finger-major human samples (F, N, 3) and frames (F, N, 3, 3).
        self.x = _as_tensor(self.human_norm.normalize(human_tips).transpose(1, 0, 2), self.device)
        self.frames = _as_tensor(human_frames.transpose(1, 0, 2, 3), self.device)
        self.index = losses.RobotIndex(self.robot_norm.normalize(data.robot_tips), data.robot_frames).to(self.device)
        self.step_scale = _as_tensor(1.0 / self.human_norm.scale, self.device)[:, None, None]
        self.use_anchor = config.uses("anchor") and all(len(a) for a in data.human_anchors)
        if config.uses("anchor") and not self.use_anchor:
            raise AnyDexRTError(
                "The anchor loss needs at least one anchor per finger; give anchors or ablate 'anchor'."
            )
        self.h_anchor = _normalised_anchors(data.human_anchors, self.human_norm, self.device) if self.use_anchor else []
        self.r_anchor = _normalised_anchors(data.robot_anchors, self.robot_norm, self.device) if self.use_anchor else []
        self.has_contact = data.contact_tips is not None
        if self.has_contact:
            # Kept in metres: the augmentation acts in the wrist frame, normalisation follows it.
            self.c_tips = _as_tensor(np.asarray(data.contact_tips, np.float64)[:, : self.n_f], self.device)
            self.c_y = _as_tensor(data.contact_labels, self.device)
            positives = self.c_y.sum(0)
            self.c_pos_weight = (len(self.c_y) - positives) / positives.clamp(min=1.0)
            self.pinch_rows = torch.nonzero(self.c_y[:, : self.n_f - 1].sum(-1) > 0)[:, 0]
        # Row vectors d turn from the glove's frame into the hand's as d @ R (R: the glove's rotation).
        rotation = np.eye(3) if data.glove_rotation is None else np.asarray(data.glove_rotation, np.float64)
        self.glove_to_hand = _as_tensor(rotation, self.device)
        self.global_finger_weights = torch.ones(self.n_f, dtype=torch.float32, device=self.device)
        self.global_finger_weights[0] = config.constants.global_motion_thumb_factor  # FINGERS[0] is the thumb
        self.gen = torch.Generator().manual_seed(config.seed)

    def _randint(self, high: int, shape: tuple[int, ...]) -> torch.Tensor:
        return torch.randint(high, shape, generator=self.gen).to(self.device)

    def _rand(self, *shape: int) -> torch.Tensor:
        return torch.rand(*shape, generator=self.gen).to(self.device)

    def _randn(self, *shape: int) -> torch.Tensor:
        return torch.randn(*shape, generator=self.gen).to(self.device)

    def mapper_losses(self, mapper: FingertipMapper) -> dict[str, torch.Tensor]:
        cfg, n_f, b = self.config, self.n_f, self.config.batch_size
        fingers = torch.arange(n_f, device=self.device)[:, None]
        rows = self._randint(self.x.shape[1], (n_f, b))
        x, frames_h = self.x[fingers, rows], self.frames[fingers, rows]
        if cfg.constants.input_jitter:
            x = x + cfg.constants.input_jitter * self._randn(n_f, b, 3)
        parts = [x]
        if cfg.uses("motion"):
            lo, hi = cfg.constants.motion_step_m
            length = (lo + (hi - lo) * self._rand(n_f, b, 1)) * self.step_scale
            dx = torch.nn.functional.normalize(self._randn(n_f, b, 3), dim=-1) * length
            parts.append(x + dx)
        if self.use_anchor:
            picks = [self._randint(len(a), (cfg.constants.anchor_batch,)) for a in self.h_anchor]
            parts.append(torch.stack([a[i] for a, i in zip(self.h_anchor, picks)]))
        out = mapper.forward_fingers(torch.cat(parts, dim=1))
        y = out[:, :b]
        terms: dict[str, torch.Tensor] = {}
        need_nearest = cfg.uses("chamfer") or cfg.uses("motion")
        nearest, frames_r = self.index.nearest(y) if need_nearest else (None, None)
        if cfg.uses("chamfer"):
            terms["chamfer"] = losses.partial_chamfer(y, nearest)
            if cfg.full_chamfer:
                robot = torch.stack([p[self._randint(len(p), (b,))] for p in self.index.points])
                terms["chamfer"] = terms["chamfer"] + losses.reverse_chamfer(y, robot)
        if cfg.uses("distance"):
            terms["distance"] = losses.distance_preservation(x, y, cfg.constants.distance_group)
        if cfg.uses("motion"):
            terms["motion"] = losses.local_motion(dx, out[:, b : 2 * b] - y, frames_h, frames_r)
            if cfg.constants.global_motion_weight > 0:
                terms["global_motion"] = cfg.constants.global_motion_weight * losses.global_motion(
                    dx @ self.glove_to_hand, out[:, b : 2 * b] - y, self.global_finger_weights
                )
        if self.use_anchor:
            robot_anchor = torch.stack([a[i] for a, i in zip(self.r_anchor, picks)])
            terms["anchor"] = losses.anchor_alignment(out[:, -cfg.constants.anchor_batch :], robot_anchor)
        if self.has_contact and cfg.constants.pinch_weight > 0 and len(self.pinch_rows):
            terms["pinch"] = cfg.constants.pinch_weight * self._pinch_term(mapper)
        return terms

    def _pinch_term(self, mapper: FingertipMapper) -> torch.Tensor:
        """Mean squared mapped robot thumb-finger distance (cm^2) over contact samples' pinching pairs."""
        rows = self.pinch_rows[self._randint(len(self.pinch_rows), (self.config.constants.contact_batch,))]
        x = self.human_norm.normalize(self.c_tips[rows]).to(torch.float32).transpose(0, 1)
        y = self.robot_norm.denormalize(mapper.forward_fingers(x).transpose(0, 1)).transpose(0, 1)  # (F, B, 3) m
        gap = ((y[1:] - y[:1]) * 100.0).square().sum(-1)  # (F - 1, B)
        labels = self.c_y[rows].T[: self.n_f - 1].to(gap.dtype)
        return (gap * labels).sum() / labels.sum().clamp(min=1.0)

    def contact_loss(self, classifier: ContactClassifier) -> torch.Tensor:
        cfg = self.config.constants
        rows = self._randint(len(self.c_tips), (cfg.contact_batch,))
        tips = augment_pinch_batch(self.c_tips[rows], cfg.contact_shift_m, cfg.contact_scale, self.gen)
        return losses.contact_bce(classifier.logits(self.human_norm.normalize(tips)), self.c_y[rows], self.c_pos_weight)


def _schedule(config: TrainConfig) -> Any:
    """Cosine decay from lr to lr * lr_final_ratio over the run, as a LambdaLR factor."""
    total, floor = max(config.total_steps - 1, 1), config.constants.lr_final_ratio
    return lambda step: floor + (1.0 - floor) * 0.5 * (1.0 + math.cos(math.pi * min(step, total) / total))


def fit(data: TrainingData, config: TrainConfig, hand_name: str = "hand") -> TrainedRetargeter:
    """Train f_m (and f_c when contact data is given) on prepared arrays; see `train` for the usual entry."""
    start = time.perf_counter()
    trainer = _Trainer(data, config)
    init = torch.Generator().manual_seed(config.seed + 1)
    mapper = FingertipMapper(trainer.n_f, init).to(trainer.device)
    classifier = ContactClassifier(trainer.n_f - 1, init).to(trainer.device) if trainer.has_contact else None
    models = [mapper] + ([classifier] if classifier is not None else [])
    optimizers = [torch.optim.Adam(m.parameters(), lr=config.constants.lr) for m in models]
    # The cosine decay is the mapper's; the classifier keeps the constant rate (decayed, it overfitted the
    # training operator: held-out pinch success 0.92 vs 0.94, false alarms twice as often).
    scheduler = torch.optim.lr_scheduler.LambdaLR(optimizers[0], _schedule(config))
    averaged = (
        AveragedModel(classifier, multi_avg_fn=get_ema_multi_avg_fn(config.contact_decay))
        if classifier is not None
        else None
    )
    history: list[dict[str, float]] = []
    bar = tqdm(total=config.total_steps, desc=f"train {hand_name}", unit="step", disable=not config.progress)
    for epoch in range(config.epochs):
        sums: dict[str, float] = {}
        for _ in range(config.steps_per_epoch):
            terms = trainer.mapper_losses(mapper)
            total = torch.stack(list(terms.values())).sum()
            optimizers[0].zero_grad(set_to_none=True)
            total.backward()
            optimizers[0].step()
            logged = {k: float(v.detach()) for k, v in terms.items()} | {"total": float(total.detach())}
            if classifier is not None:
                bce = 0.0
                for _ in range(config.constants.contact_steps_per_step):
                    loss = trainer.contact_loss(classifier)
                    optimizers[1].zero_grad(set_to_none=True)
                    loss.backward()
                    optimizers[1].step()
                    averaged.update_parameters(classifier)
                    bce += float(loss.detach()) / config.constants.contact_steps_per_step
                logged["contact"] = bce
            scheduler.step()
            for k, v in logged.items():
                sums[k] = sums.get(k, 0.0) + v
            bar.update(1)
            bar.set_postfix({k: f"{v:.3g}" for k, v in logged.items()}, refresh=False)
        history.append({"epoch": epoch + 1, **{k: v / config.steps_per_epoch for k, v in sums.items()}})
    bar.close()
    if averaged is not None:
        classifier = averaged.module
    for m in (mapper, classifier):
        if m is not None:
            m.eval()
    return TrainedRetargeter(
        hand_name=hand_name,
        fingers=tuple(data.fingers),
        mapper=mapper,
        contact=classifier,
        human_norm=trainer.human_norm,
        robot_norm=trainer.robot_norm,
        config=config,
        history=history,
        train_seconds=time.perf_counter() - start,
    )


def train(
    hand: HandModel,
    human: HumanData,
    anchors: AnchorSet | None,
    config: TrainConfig | None = None,
    contact_data: HumanData | None = None,
) -> TrainedRetargeter:
    """Train a retargeter for `hand` on a human recording, with the operator's anchors.

    The robot samples are the hand's cached `config.constants.robot_sampler` table with `robot_headroom` (the solver
    searches the table without it); the robot anchors come from the
    hand model (`robot_anchors`), paired with the interpolated human anchors by t. `anchors` may be None
    only when the anchor term is ablated. Contact data: `contact_data` (labelled pinch / non-pinch
    poses), else the recording itself when its labels hold both classes for every thumb-finger pair,
    else the simulated operator's labelled glove poses carried into its space.
    """
    config = config or TrainConfig()
    n_f = len(hand.fingers)
    constants = config.constants
    table = sample_table(hand, constants.robot_sampler, config.robot_table_size, headroom=constants.robot_headroom)
    if anchors is None:
        if config.uses("anchor"):
            raise AnyDexRTError(
                "Training with the anchor loss needs anchors; record them, use the simulated operator's, or ablate "
                "'anchor'."
            )
        human_anchors = robot_anchors = [np.zeros((0, 3))] * n_f
    else:
        human_anchors, robot_anchors = anchor_pairs(hand, anchors)
    if contact_data is None:
        labels = None if human.labels is None else np.asarray(human.labels)[:, : n_f - 1]
        both_classes = labels is not None and bool(
            labels.any(axis=0).all() and (~labels.astype(bool)).any(axis=0).all()
        )
        contact_data = human if both_classes else simulated_contact_data(human, seed=config.seed)
    if contact_data.labels is None:
        raise AnyDexRTError("The contact data has no pinch labels; give labelled pinch / non-pinch poses.")
    contact_tips, contact_labels = widen_pinches(
        np.asarray(contact_data.fingertips, np.float64)[:, :n_f],
        np.asarray(contact_data.labels)[:, : n_f - 1],
        config.constants.contact_widen_m,
        config.seed,
    )
    data = TrainingData(
        fingers=tuple(hand.fingers),
        human_tips=np.asarray(human.fingertips, np.float64)[:, :n_f],
        human_frames=np.asarray(human.frames)[:, :n_f],
        robot_tips=table.tips,
        robot_frames=table.frames,
        human_anchors=human_anchors,
        robot_anchors=robot_anchors,
        contact_tips=contact_tips,
        contact_labels=contact_labels.astype(np.float32),
        glove_rotation=None if anchors is None else glove_rotation(anchors),
    )
    trained = fit(data, config, hand.name)
    trained.palm_length_m = None if human.keypoints is None else operator_palm_length(human.keypoints)
    return trained
