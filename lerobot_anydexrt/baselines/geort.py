"""GeoRT baseline (geometric retargeting), re-implemented from its paper's description.

GeoRT treats retargeting as aligning the human and robot fingertip spaces and amortises it into one
feed-forward network per finger:

1. a per-finger neural FK (that finger's joints normalised to [-1, 1] -> tip xyz), fitted with MSE on
   uniform joint samples and then frozen, so the IK can be trained through a cheap differentiable
   stand-in for the hand;
2. a per-finger IK (human tip xyz, raw metres in the shared wrist frame -> tanh joints in [-1, 1]),
   trained through the frozen FK with
   ``L_dir + 80 L_chamfer + 0.1 L_curvature + 1.0 L_pinch`` (its collision term is unused; the terms
   live in `geort_losses`).

Only the four loss weights are tuned per method (`N_HYPERPARAMETERS`, the benchmark's Table 2). There is
no input normalisation: GeoRT assumes human and robot share frame and metric scale, which is exactly the
calibration assumption AnyDexRT removes. All fingers are evaluated in one batched call (stacked
weights, `BatchedMLP`); a joint shared by several fingers takes the average of their predictions and a
joint of no finger stays at the hand's neutral value.

`GeoRT.retarget` follows the metrics' retargeter protocol (`q_init` is ignored: the network has no
state); `GeoRT.map_fingertips` gives the neural-FK tips GeoRT's own losses see (its mapper level).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import torch
from safetensors import SafetensorError
from safetensors.torch import load_file, save_file
from torch import nn
from tqdm import tqdm

from lerobot_anydexrt.baselines.geort_losses import geort_losses, pinch_frames
from lerobot_anydexrt.errors import AnyDexRTError, ArtifactError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.hands.tables import sample_table
from lerobot_anydexrt.metrics._checks import checked
from lerobot_anydexrt.retarget.mlp import BatchedMLP

FORMAT_VERSION = 1
HIDDEN = 64  # 128 costs ~3x per CPU step for 0.9 vs 1.3 mm neural-FK error (Allegro)
FK_HIDDEN_LAYERS = 3
IK_HIDDEN_LAYERS = 2
CHAMFER_ROBOT_SAMPLES = 2048  # robot fingertip samples per finger per step
FK_HOLDOUT = 0.02  # share of the joint samples kept aside to report the neural FK error
_INFERENCE_CHUNK = 65_536
_WEIGHTS_FILE = "geort.safetensors"
_META_FILE = "geort.json"


@dataclass(frozen=True)
class LossWeights:
    """GeoRT's objective weights: its only tuned hyper-parameters."""

    direction: float = 1.0
    chamfer: float = 80.0
    curvature: float = 0.1
    pinch: float = 1.0


N_HYPERPARAMETERS = len(fields(LossWeights))
LOSS_TERMS: tuple[str, ...] = tuple(f.name for f in fields(LossWeights))


@dataclass(frozen=True)
class GeoRTConfig:
    """Training length and optimiser settings (steps are optimiser steps, not epochs)."""

    # Its held-out scores stop improving by then on the benchmark's protocol (docs/decisions.md, "GeoRT").
    steps: int = 1000
    lr: float = 1e-4
    batch: int = 2048
    seed: int = 0
    fk_steps: int = 2000
    fk_lr: float = 1e-3
    fk_samples: int = 100_000
    device: str = "cpu"
    weights: LossWeights = field(default_factory=LossWeights)

    def __post_init__(self) -> None:
        for name in ("steps", "batch", "fk_steps", "fk_samples"):
            if int(getattr(self, name)) < 1:
                raise AnyDexRTError(f"GeoRTConfig.{name} must be a positive integer, got {getattr(self, name)}.")
        if not (self.lr > 0 and self.fk_lr > 0):
            raise AnyDexRTError(f"GeoRTConfig learning rates must be positive, got lr={self.lr}, fk_lr={self.fk_lr}.")

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GeoRTConfig:
        return cls(**{**data, "weights": LossWeights(**data["weights"])})


class Hand(Protocol):
    """The part of `HandModel` GeoRT needs."""

    name: str
    fingers: tuple[str, ...]
    joint_names: list[str]
    finger_joints: dict[str, np.ndarray]
    lower: np.ndarray
    upper: np.ndarray

    def neutral_q(self) -> np.ndarray: ...


class JointSamples(Protocol):
    """A uniform joint sample table (`hands.tables.SampleTable` satisfies it)."""

    q: np.ndarray  # (M, D)
    tips: np.ndarray  # (M, F, 3)


class GeoRT(nn.Module):
    """A trained (or loaded) GeoRT model for one hand: per-finger neural FK and IK networks."""

    def __init__(
        self,
        hand_name: str,
        urdf_hash: str,
        fingers: tuple[str, ...],
        joint_names: tuple[str, ...],
        finger_joints: list[list[int]],
        lower: np.ndarray,
        upper: np.ndarray,
        neutral: np.ndarray,
        config: GeoRTConfig,
        generator: torch.Generator | None = None,
    ) -> None:
        super().__init__()
        self.hand_name = hand_name
        self.urdf_hash = urdf_hash
        self.fingers = tuple(fingers)
        self.joint_names = tuple(joint_names)
        self.finger_joints = [list(map(int, j)) for j in finger_joints]
        self.config = config
        self.fk_error_mm: list[float] = []
        self.history: dict[str, list[float]] = {}
        self.train_seconds: dict[str, float] = {}
        n_f, width = len(fingers), max(len(j) for j in finger_joints)
        index = torch.zeros(n_f, width, dtype=torch.long)
        mask = torch.zeros(n_f, width)
        for i, joints in enumerate(finger_joints):
            index[i, : len(joints)] = torch.tensor(joints, dtype=torch.long)
            mask[i, : len(joints)] = 1.0
        count = torch.zeros(len(joint_names)).index_add_(0, index.flatten(), mask.flatten())
        self.register_buffer("joint_index", index)
        self.register_buffer("joint_mask", mask[:, None, :])
        self.register_buffer("joint_count", count)
        self.register_buffer("lower", torch.as_tensor(lower, dtype=torch.float32))
        self.register_buffer("upper", torch.as_tensor(upper, dtype=torch.float32))
        self.register_buffer("neutral", torch.as_tensor(neutral, dtype=torch.float32))
        self.register_buffer("tip_mean", torch.zeros(n_f, 1, 3))
        self.register_buffer("tip_scale", torch.ones(n_f, 1, 3))
        self.fk = BatchedMLP(n_f, (width, *[HIDDEN] * FK_HIDDEN_LAYERS, 3), generator)
        self.ik = BatchedMLP(n_f, (3, *[HIDDEN] * IK_HIDDEN_LAYERS, width), generator)

    @classmethod
    def for_hand(cls, hand: Hand, config: GeoRTConfig, generator: torch.Generator | None = None) -> GeoRT:
        """An untrained model laid out for `hand`, after checking the hand fits GeoRT's assumptions."""
        fingers = tuple(hand.fingers)
        if not 1 <= len(fingers) <= len(FINGERS) or fingers != FINGERS[: len(fingers)]:
            raise AnyDexRTError(f"the hand's fingers {fingers} must be a prefix of {FINGERS} for GeoRT.")
        lower, upper = np.asarray(hand.lower, np.float64), np.asarray(hand.upper, np.float64)
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
            raise AnyDexRTError(
                f"hand {hand.name} needs finite joint limits with upper > lower for GeoRT's [-1, 1] joints."
            )
        finger_joints = [np.asarray(hand.finger_joints[f], dtype=np.int64).tolist() for f in fingers]
        empty = [f for f, j in zip(fingers, finger_joints) if not j]
        if empty:
            raise AnyDexRTError(f"hand {hand.name}: finger {empty[0]} has no actuated joints, so GeoRT cannot move it.")
        return cls(
            hand.name,
            str(getattr(hand, "urdf_hash", "")),
            fingers,
            tuple(hand.joint_names),
            finger_joints,
            lower,
            upper,
            np.asarray(hand.neutral_q(), np.float64),
            config,
            generator,
        )

    # -- joint spaces ---------------------------------------------------------------------------------

    def normalise(self, q: torch.Tensor) -> torch.Tensor:
        """Hand joints (B, D) -> each finger's joints in [-1, 1], padded with zeros (F, B, J)."""
        span = self.upper - self.lower
        qn = 2.0 * (q - self.lower) / span - 1.0
        return qn[:, self.joint_index].permute(1, 0, 2) * self.joint_mask

    def denormalise(self, qn: torch.Tensor) -> torch.Tensor:
        """Per-finger [-1, 1] joints (F, B, J) -> hand joints (B, D): shared joints averaged, others neutral."""
        n_f, batch, width = qn.shape
        span = (self.upper - self.lower)[self.joint_index][:, None, :]
        q_f = (self.lower[self.joint_index][:, None, :] + 0.5 * (qn + 1.0) * span) * self.joint_mask
        total = torch.zeros(batch, len(self.joint_names), dtype=qn.dtype, device=qn.device)
        total.index_add_(1, self.joint_index.flatten(), q_f.permute(1, 0, 2).reshape(batch, n_f * width))
        moved = self.joint_count > 0
        return torch.where(moved, total / self.joint_count.clamp_min(1.0), self.neutral)

    # -- networks -------------------------------------------------------------------------------------

    def neural_fk(self, qn: torch.Tensor) -> torch.Tensor:
        """Per-finger [-1, 1] joints (F, B, J) -> predicted fingertips (F, B, 3) in metres."""
        return self.fk(qn * self.joint_mask) * self.tip_scale + self.tip_mean

    def ik_normalised(self, x: torch.Tensor) -> torch.Tensor:
        """Human fingertips, finger-major (F, B, 3) metres -> per-finger joints (F, B, J) in [-1, 1]."""
        return torch.tanh(self.ik(x)) * self.joint_mask

    def map_fingers(self, x: torch.Tensor) -> torch.Tensor:
        """GeoRT's mapping f(x) = FK(IK(x)), finger-major (F, B, 3) -> (F, B, 3)."""
        return self.neural_fk(self.ik_normalised(x))

    # -- the retargeter protocol ------------------------------------------------------------------------

    def _finger_major(self, x: object, shape: tuple) -> torch.Tensor:
        tips = checked("the human fingertips", x, shape)
        flat = torch.as_tensor(tips.reshape(-1, len(FINGERS), 3)[:, : len(self.fingers)], dtype=torch.float32)
        return flat.transpose(0, 1).to(self.lower.device)

    @torch.no_grad()
    def retarget(self, x: np.ndarray, q_init: np.ndarray | None = None) -> np.ndarray:
        """Human fingertips (N, 5, 3) in the shared wrist frame -> joints (N, D); `q_init` is ignored."""
        xf = self._finger_major(x, (None, len(FINGERS), 3))
        chunks = [self.denormalise(self.ik_normalised(c)) for c in xf.split(_INFERENCE_CHUNK, dim=1)]
        return torch.cat(chunks).double().cpu().numpy()

    @torch.no_grad()
    def map_fingertips(self, x: np.ndarray) -> np.ndarray:
        """Human fingertips (..., 5, 3) -> GeoRT's neural-FK robot fingertips (..., F, 3)."""
        lead = np.shape(x)[:-2]
        xf = self._finger_major(x, (*[None] * len(lead), len(FINGERS), 3))
        tips = torch.cat([self.map_fingers(c) for c in xf.split(_INFERENCE_CHUNK, dim=1)], dim=1)
        return tips.transpose(0, 1).double().cpu().numpy().reshape(*lead, len(self.fingers), 3)

    # -- persistence ----------------------------------------------------------------------------------

    def save(self, directory: str | Path) -> Path:
        """Write `geort.safetensors` (weights, buffers) and `geort.json` (layout, config, log) to `directory`."""
        out = Path(directory)
        out.mkdir(parents=True, exist_ok=True)
        tensors = {k: v.detach().cpu().contiguous() for k, v in self.state_dict().items()}
        save_file(tensors, str(out / _WEIGHTS_FILE))
        meta = {
            "format": "geort",
            "version": FORMAT_VERSION,
            "hand": self.hand_name,
            "urdf_hash": self.urdf_hash,
            "fingers": list(self.fingers),
            "joint_names": list(self.joint_names),
            "finger_joints": self.finger_joints,
            "config": asdict(self.config),
            "fk_error_mm": self.fk_error_mm,
            "train_seconds": self.train_seconds,
            "history": self.history,
        }
        (out / _META_FILE).write_text(json.dumps(meta, indent=1))
        return out

    @classmethod
    def load(cls, directory: str | Path, hand: Hand | None = None, device: str = "cpu") -> GeoRT:
        """Read a model written by `save`; with `hand`, refuse one trained for another hand or URDF."""
        src = Path(directory)
        try:
            meta = json.loads((src / _META_FILE).read_text())
            tensors = load_file(str(src / _WEIGHTS_FILE))
        except (OSError, ValueError, SafetensorError) as exc:
            raise ArtifactError(
                f"cannot read a GeoRT model from {src} ({exc}); train and save one there first."
            ) from None
        if meta.get("format") != "geort" or meta.get("version") != FORMAT_VERSION:
            raise ArtifactError(f"{src} is not a GeoRT model of format version {FORMAT_VERSION}; retrain it.")
        if hand is not None and (meta["hand"], meta["urdf_hash"], meta["joint_names"]) != (
            hand.name,
            str(getattr(hand, "urdf_hash", "")),
            list(hand.joint_names),
        ):
            raise ArtifactError(
                f"the GeoRT model in {src} was trained for hand {meta['hand']} (or another URDF), not {hand.name}."
            )
        n_joints = len(meta["joint_names"])
        model = cls(
            meta["hand"],
            meta["urdf_hash"],
            tuple(meta["fingers"]),
            tuple(meta["joint_names"]),
            meta["finger_joints"],
            np.zeros(n_joints),
            np.ones(n_joints),
            np.zeros(n_joints),
            GeoRTConfig.from_dict(meta["config"]),
        )
        try:
            model.load_state_dict(tensors, strict=True)
        except RuntimeError:
            raise ArtifactError(
                f"the GeoRT weights in {src} do not match its geort.json; retrain and save again."
            ) from None
        model.fk_error_mm = meta["fk_error_mm"]
        model.train_seconds = meta["train_seconds"]
        model.history = meta["history"]
        return model.to(device).eval()


# -- training -----------------------------------------------------------------------------------------


def _fit_fk(
    model: GeoRT, q: torch.Tensor, tips: torch.Tensor, config: GeoRTConfig, gen: torch.Generator, progress: bool
) -> None:
    """Fit the neural FK on joint samples q (M, D) -> tips (F, M, 3) (MSE on standardised tips), report
    its held-out tip error, then freeze it."""
    device = config.device
    qn = model.normalise(q)  # (F, M, J)
    order = torch.randperm(len(q), generator=gen, device=device)
    n_test = max(1, int(round(FK_HOLDOUT * len(q))))
    if len(q) - n_test < 1:
        raise AnyDexRTError(f"GeoRT's neural FK needs at least 2 joint samples, got {len(q)}.")
    test, train = order[:n_test], order[n_test:]
    model.tip_mean.copy_(tips[:, train].mean(dim=1, keepdim=True))
    model.tip_scale.copy_(tips[:, train].std(dim=1, keepdim=True).clamp_min(1e-4))
    optimiser = torch.optim.AdamW(model.fk.parameters(), lr=config.fk_lr)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, config.fk_steps, eta_min=config.fk_lr * 0.01)
    bar = tqdm(range(config.fk_steps), desc=f"GeoRT FK {model.hand_name}", disable=not progress, leave=False)
    for _ in bar:
        pick = train[torch.randint(len(train), (config.batch,), generator=gen, device=device)]
        target = (tips[:, pick] - model.tip_mean) / model.tip_scale
        loss = (model.fk(qn[:, pick] * model.joint_mask) - target).square().mean()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        schedule.step()
        bar.set_postfix(mse=f"{loss.item():.2e}", refresh=False)
    model.fk.requires_grad_(False)
    with torch.no_grad():
        error = torch.linalg.norm(model.neural_fk(qn[:, test]) - tips[:, test], dim=-1).mean(dim=1)
    model.fk_error_mm = (1000.0 * error).tolist()


def _fit_ik(
    model: GeoRT,
    human: torch.Tensor,
    robot: torch.Tensor,
    config: GeoRTConfig,
    gen: torch.Generator,
    progress: bool,
    on_step: Callable[[int, GeoRT], None] | None = None,
) -> None:
    """Train the IK through the frozen FK on GeoRT's weighted objective, logging every term per step.

    human: frames (N, F, 3); robot: fingertip samples (F, M, 3) for the Chamfer term; `on_step(step, model)`
    is called after each optimiser step (1-based), e.g. to score checkpoints of one run.
    """
    device, batch = config.device, config.batch
    per_finger = human.transpose(0, 1)  # (F, N, 3)
    pinching, pinch_pairs = pinch_frames(human)
    weights = asdict(config.weights)
    optimiser = torch.optim.AdamW(model.ik.parameters(), lr=config.lr)
    model.history = {name: [] for name in (*LOSS_TERMS, "total")}
    finger = torch.arange(len(model.fingers), device=device)[:, None]
    bar = tqdm(range(config.steps), desc=f"GeoRT IK {model.hand_name}", disable=not progress, leave=False)
    for step in bar:
        rows = torch.randint(human.shape[0], (len(model.fingers), batch), generator=gen, device=device)
        x = per_finger[finger, rows]  # each finger resampled independently
        r = torch.randint(robot.shape[1], (len(model.fingers), CHAMFER_ROBOT_SAMPLES), generator=gen, device=device)
        if len(pinching):
            p = torch.randint(len(pinching), (batch,), generator=gen, device=device)
            pinch_x, pinch_mask = pinching[p].transpose(0, 1), pinch_pairs[p].float()
        else:
            pinch_x, pinch_mask = per_finger[:, :0], torch.zeros(0, len(model.fingers) - 1, device=device)
        terms = geort_losses(model.map_fingers, x, pinch_x, pinch_mask, robot[finger, r], gen)
        total = sum(weights[name] * value for name, value in terms.items())
        optimiser.zero_grad(set_to_none=True)
        total.backward()
        optimiser.step()
        logged = torch.stack([*terms.values(), total.detach()]).tolist()
        for name, value in zip(model.history, logged):
            model.history[name].append(value)
        bar.set_postfix(loss=f"{logged[-1]:.3f}", refresh=False)
        if on_step is not None:
            on_step(step + 1, model)


def train_geort(
    hand: Hand,
    human_tips: np.ndarray,
    config: GeoRTConfig = GeoRTConfig(),
    samples: JointSamples | None = None,
    progress: bool = True,
    on_step: Callable[[int, GeoRT], None] | None = None,
) -> GeoRT:
    """Train GeoRT for `hand` on human fingertips (N, 5, 3) in the shared wrist frame (metres).

    `samples` are the uniform joint samples for the neural FK and the Chamfer targets; by default the
    hand's cached `sample_table(hand, "uniform", n=config.fk_samples, seed=config.seed)`. The same
    config and data give the same model. `on_step(step, model)` runs after each IK step.
    """
    human = checked("the human fingertips", human_tips, (None, len(FINGERS), 3))
    init = torch.Generator().manual_seed(config.seed)
    model = GeoRT.for_hand(hand, config, init).to(config.device)
    if samples is None:
        samples = sample_table(hand, sampler="uniform", n=config.fk_samples, seed=config.seed)
    q = checked("the joint samples' q", samples.q, (None, len(model.joint_names)))
    tips = checked("the joint samples' tips", samples.tips, (len(q), len(model.fingers), 3))
    as_tensor = lambda a: torch.as_tensor(a, dtype=torch.float32, device=config.device)  # noqa: E731
    gen = torch.Generator(device=config.device).manual_seed(config.seed)
    start = time.perf_counter()
    robot = as_tensor(tips).transpose(0, 1)  # (F, M, 3)
    _fit_fk(model, as_tensor(q), robot, config, gen, progress)
    fk_done = time.perf_counter()
    _fit_ik(model, as_tensor(human[:, : len(model.fingers)]), robot, config, gen, progress, on_step)
    model.train_seconds = {"fk": fk_done - start, "ik": time.perf_counter() - fk_done}
    if not all(math.isfinite(v) for v in model.history["total"]):
        raise AnyDexRTError("GeoRT training diverged (non-finite loss); check the human data is in metres.")
    return model.eval()
