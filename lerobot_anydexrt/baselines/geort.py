"""GeoRT baseline, re-implemented from its published description (`docs/benchmarks.md`, "GeoRT").

GeoRT treats retargeting as aligning the human and robot fingertip spaces and amortises it into one
feed-forward network per finger:

1. a per-finger neural FK (that finger's joints normalised to [-1, 1] -> tip xyz in metres), fitted with
   MSE on uniform joint samples (Adam 5e-4, batch 256, 200 epochs) and then frozen, so the IK trains
   through a cheap differentiable stand-in for the hand;
2. a per-finger IK (human tip xyz, raw metres in the shared wrist frame -> tanh joints in [-1, 1]),
   trained through the frozen FK (AdamW 1e-4, batch 2048, 200 epochs over 50k resampled points per
   finger) with ``L_dir + 80 L_chamfer + 0.1 L_curvature + 1.0 L_pinch`` (terms in `geort_losses`).

Both networks have two hidden layers of width 128, each followed by LeakyReLU and BatchNorm1d. There is
no input normalisation (GeoRT assumes human and robot share frame and metric scale): the BatchNorm
layers rescale the centimetre-sized input variation, which a plain MLP on metre inputs cannot do, so
the map keeps its spread. All fingers run in one batched call (stacked weights); a joint shared by
several fingers takes the average of their predictions and a joint of no finger stays neutral.

`GeoRT.retarget` follows the metrics' retargeter protocol (`q_init` is ignored: the network has no
state); `GeoRT.map_fingertips` gives the neural-FK tips GeoRT's own losses see (its mapper level).
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import time
from collections.abc import Callable, Iterator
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
from lerobot_anydexrt.metrics._checks import checked

FORMAT_VERSION = 2
HIDDEN = 128
HIDDEN_LAYERS = 2
LEAKY_SLOPE = 0.01  # torch's LeakyReLU default
CHAMFER_ROBOT_SAMPLES = 2048  # robot fingertip samples per finger per step
FK_HOLDOUT = 0.02  # share of the joint samples kept aside to report the neural FK error
_INFERENCE_CHUNK = 65_536
_WEIGHTS_FILE = "geort.safetensors"
_META_FILE = "geort.json"


def epoch_steps(points: int, batch: int, epochs: int) -> int:
    """Optimiser steps of `epochs` passes over `points` samples in batches of `batch` (last batch partial)."""
    return epochs * math.ceil(points / batch)


@dataclass(frozen=True)
class LossWeights:
    """GeoRT's objective weights: the hyper-parameters its recipe sets (the same for every hand)."""

    direction: float = 1.0
    chamfer: float = 80.0
    curvature: float = 0.1
    pinch: float = 1.0


N_HYPERPARAMETERS = len(fields(LossWeights))
LOSS_TERMS: tuple[str, ...] = tuple(f.name for f in fields(LossWeights))
HUMAN_POINTS = 50_000  # human points per finger after GeoRT's resampling
HUMAN_VOXEL_M = 0.001  # voxel size of GeoRT's de-duplication before resampling
IK_EPOCHS = 200
FK_EPOCHS = 200
FK_BATCH = 256


@dataclass(frozen=True)
class GeoRTConfig:
    """Training settings; the defaults are GeoRT's schedule, counted in optimiser steps.

    `steps` = 200 epochs of ceil(50k / 2048) = 25 batches; the neural FK runs `fk_epochs` passes over
    the joint samples in batches of `fk_batch`.
    """

    steps: int = epoch_steps(HUMAN_POINTS, 2048, IK_EPOCHS)
    lr: float = 1e-4
    batch: int = 2048
    seed: int = 0
    fk_epochs: int = FK_EPOCHS
    fk_batch: int = FK_BATCH
    fk_lr: float = 5e-4
    fk_samples: int = 100_000
    fk_seed: int = 0  # GeoRT fits one neural FK per hand and reuses it for every IK run
    human_points: int = HUMAN_POINTS
    device: str = "cpu"
    weights: LossWeights = field(default_factory=LossWeights)

    def __post_init__(self) -> None:
        for name in ("steps", "batch", "fk_epochs", "fk_batch", "fk_samples", "human_points"):
            if int(getattr(self, name)) < 1:
                raise AnyDexRTError(f"GeoRTConfig.{name} must be a positive integer, got {getattr(self, name)}.")
        if not (self.lr > 0 and self.fk_lr > 0):
            raise AnyDexRTError(f"GeoRTConfig learning rates must be positive, got lr={self.lr}, fk_lr={self.fk_lr}.")

    @property
    def fk_steps(self) -> int:
        """Neural-FK optimiser steps: `fk_epochs` passes over the training share of `fk_samples`."""
        return epoch_steps(self.fk_samples - _holdout_count(self.fk_samples), self.fk_batch, self.fk_epochs)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> GeoRTConfig:
        return cls(**{**data, "weights": LossWeights(**data["weights"])})


def _holdout_count(n: int) -> int:
    return max(1, int(round(FK_HOLDOUT * n)))


class FingerMLPs(nn.Module):
    """F independent MLPs, each hidden layer followed by LeakyReLU and BatchNorm1d: (F, B, in) -> (F, B, out).

    The weights of all fingers are stacked so each layer is one `torch.baddbmm`; one BatchNorm1d over
    F x width channels keeps each finger's statistics its own.
    """

    def __init__(self, n_nets: int, n_in: int, n_out: int, generator: torch.Generator | None = None) -> None:
        super().__init__()
        sizes = (n_in, *[HIDDEN] * HIDDEN_LAYERS, n_out)
        self.n_nets, self.sizes = n_nets, sizes
        for layer, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
            bound = 1.0 / math.sqrt(a)  # nn.Linear's default initialisation, drawn per finger
            self.register_parameter(
                f"w{layer}", nn.Parameter((torch.rand(n_nets, a, b, generator=generator) * 2 - 1) * bound)
            )
            self.register_parameter(
                f"b{layer}", nn.Parameter((torch.rand(n_nets, 1, b, generator=generator) * 2 - 1) * bound)
            )
        self.norms = nn.ModuleList(nn.BatchNorm1d(n_nets * HIDDEN) for _ in range(HIDDEN_LAYERS))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x
        for layer in range(len(self.sizes) - 1):
            h = torch.baddbmm(getattr(self, f"b{layer}"), h, getattr(self, f"w{layer}"))
            if layer < HIDDEN_LAYERS:
                h = nn.functional.leaky_relu(h, LEAKY_SLOPE)
                batch = h.shape[1]
                flat = self.norms[layer](h.transpose(0, 1).reshape(batch, -1))
                h = flat.reshape(batch, self.n_nets, -1).transpose(0, 1)
        return h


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
        fk_generator: torch.Generator | None = None,
        ik_generator: torch.Generator | None = None,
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
        # The neural FK predicts standardised tips (per finger and axis); the scale is the training tips'.
        self.register_buffer("tip_mean", torch.zeros(n_f, 1, 3))
        self.register_buffer("tip_scale", torch.ones(n_f, 1, 3))
        self.fk = FingerMLPs(n_f, width, 3, fk_generator)
        self.ik = FingerMLPs(n_f, 3, width, ik_generator)

    @classmethod
    def for_hand(cls, hand: Hand, config: GeoRTConfig) -> GeoRT:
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
            torch.Generator().manual_seed(config.fk_seed),
            torch.Generator().manual_seed(config.seed),
        )

    def train(self, mode: bool = True) -> GeoRT:
        """As `nn.Module.train`, except that a fitted neural FK stays frozen in eval mode."""
        super().train(mode)
        if self.fk_error_mm:
            self.fk.eval()
        return self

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


def _epoch_batches(n: int, batch: int, gen: torch.Generator, device: str, rows: int = 1) -> Iterator[torch.Tensor]:
    """Endless shuffled epochs over n items, `rows` independent shuffles at once: index batches (rows, <=batch)."""
    while True:
        order = torch.argsort(torch.rand(rows, n, generator=gen, device=device), dim=1)
        yield from order.split(batch, dim=1)


def _fit_fk(
    model: GeoRT, q: torch.Tensor, tips: torch.Tensor, config: GeoRTConfig, gen: torch.Generator, progress: bool
) -> None:
    """Fit the neural FK on joint samples q (M, D) -> tips (F, M, 3) (MSE on standardised tips), report its held-out
    tip error, then freeze it (eval mode: BatchNorm uses its running statistics from then on)."""
    device = config.device
    qn = model.normalise(q)  # (F, M, J)
    n_test = _holdout_count(len(q))
    if len(q) - n_test < 1:
        raise AnyDexRTError(f"GeoRT's neural FK needs at least 2 joint samples, got {len(q)}.")
    order = torch.randperm(len(q), generator=gen, device=device)
    test, train = order[:n_test], order[n_test:]
    model.tip_mean.copy_(tips[:, train].mean(dim=1, keepdim=True))
    model.tip_scale.copy_(tips[:, train].std(dim=1, keepdim=True).clamp_min(1e-4))
    optimiser = torch.optim.Adam(model.fk.parameters(), lr=config.fk_lr)
    batches = _epoch_batches(len(train), config.fk_batch, gen, device)
    model.fk.train()
    bar = tqdm(range(config.fk_steps), desc=f"GeoRT FK {model.hand_name}", disable=not progress, leave=False)
    for _ in bar:
        pick = train[next(batches)[0]]
        target = (tips[:, pick] - model.tip_mean) / model.tip_scale
        loss = (model.fk(qn[:, pick] * model.joint_mask) - target).square().mean()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()
        bar.set_postfix(mse=f"{loss.item():.2e}", refresh=False)
    model.fk.eval().requires_grad_(False)
    with torch.no_grad():
        error = torch.linalg.norm(model.neural_fk(qn[:, test]) - tips[:, test], dim=-1).mean(dim=1)
    model.fk_error_mm = (1000.0 * error).tolist()


def resample_human(human: np.ndarray, points: int, rng: np.random.Generator) -> np.ndarray:
    """GeoRT's human point set: per finger, one point per occupied 1 mm voxel, drawn back up to `points`.

    human: fingertips (N, F, 3); returns (F, points, 3). The voxel step evens out where the recording
    dwelt, so each finger's workspace counts by its extent rather than by its time.
    """
    out = []
    for finger in np.moveaxis(np.asarray(human, np.float64), 1, 0):
        voxels = np.floor(finger / HUMAN_VOXEL_M).astype(np.int64)
        _, first = np.unique(voxels, axis=0, return_index=True)
        kept = finger[np.sort(first)]
        out.append(kept[rng.integers(0, len(kept), points)])
    return np.stack(out).astype(np.float32)


def _fit_ik(
    model: GeoRT,
    human: torch.Tensor,
    points: torch.Tensor,
    robot: torch.Tensor,
    config: GeoRTConfig,
    gen: torch.Generator,
    progress: bool,
    on_step: Callable[[int, GeoRT], None] | None = None,
) -> None:
    """Train the IK through the frozen FK on GeoRT's weighted objective, logging every term per step.

    human: whole frames (N, F, 3) for the pinch term; points: each finger's resampled points (F, P, 3),
    shuffled per finger every epoch; robot: fingertip samples (F, M, 3) for the Chamfer term.
    `on_step(step, model)` is called after each optimiser step (1-based), e.g. to score checkpoints.
    """
    device, batch, n_f = config.device, config.batch, len(model.fingers)
    pinching, pinch_pairs = pinch_frames(human)
    weights = asdict(config.weights)
    optimiser = torch.optim.AdamW(model.ik.parameters(), lr=config.lr)
    model.history = {name: [] for name in (*LOSS_TERMS, "total")}
    finger = torch.arange(n_f, device=device)[:, None]
    batches = _epoch_batches(points.shape[1], batch, gen, device, rows=n_f)
    model.ik.train()
    bar = tqdm(range(config.steps), desc=f"GeoRT IK {model.hand_name}", disable=not progress, leave=False)
    for step in bar:
        x = points[finger, next(batches)]
        r = torch.randint(robot.shape[1], (n_f, CHAMFER_ROBOT_SAMPLES), generator=gen, device=device)
        if len(pinching):
            p = torch.randint(len(pinching), (x.shape[1],), generator=gen, device=device)
            pinch_x, pinch_mask = pinching[p].transpose(0, 1), pinch_pairs[p].float()
        else:
            pinch_x, pinch_mask = points[:, :0], torch.zeros(0, n_f - 1, device=device)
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
            model.ik.eval()
            on_step(step + 1, model)
            model.ik.train()
    model.ik.eval()


def fk_key(hand: Hand, config: GeoRTConfig) -> str:
    """What a neural FK depends on: the hand's URDF and the FK's schedule, data and seed."""
    data = [hand.name, str(getattr(hand, "urdf_hash", "")), FORMAT_VERSION, HIDDEN, HIDDEN_LAYERS]
    data += [config.fk_epochs, config.fk_batch, config.fk_lr, config.fk_samples, config.fk_seed]
    return hashlib.sha256(json.dumps(data).encode()).hexdigest()[:16]


def _neural_fk(
    model: GeoRT, hand: Hand, config: GeoRTConfig, samples: JointSamples, fk_dir: Path | None, progress: bool
) -> None:
    """Fit the model's neural FK on `samples`, or load the one fitted before under `fk_dir` (same `fk_key`)."""
    path = None if fk_dir is None else Path(fk_dir) / f"geort-fk-{hand.name}-{fk_key(hand, config)}"
    if path is not None and (path / _META_FILE).is_file():
        saved = load_file(str(path / _WEIGHTS_FILE))
        model.tip_mean.copy_(saved.pop("tip_mean"))
        model.tip_scale.copy_(saved.pop("tip_scale"))
        model.fk.load_state_dict(saved)
        model.fk_error_mm = json.loads((path / _META_FILE).read_text())["fk_error_mm"]
        model.fk.to(config.device).eval().requires_grad_(False)
        return
    q = checked("the joint samples' q", samples.q, (None, len(model.joint_names)))
    tips = checked("the joint samples' tips", samples.tips, (len(q), len(model.fingers), 3))
    as_tensor = lambda a: torch.as_tensor(a, dtype=torch.float32, device=config.device)  # noqa: E731
    gen = torch.Generator(device=config.device).manual_seed(config.fk_seed)
    _fit_fk(model, as_tensor(q), as_tensor(tips).transpose(0, 1), config, gen, progress)
    if path is not None:
        partial = path.with_name(f"{path.name}.{os.getpid()}.tmp")
        partial.mkdir(parents=True, exist_ok=True)
        tensors = {**model.fk.state_dict(), "tip_mean": model.tip_mean, "tip_scale": model.tip_scale}
        save_file({k: v.detach().cpu().contiguous() for k, v in tensors.items()}, str(partial / _WEIGHTS_FILE))
        (partial / _META_FILE).write_text(json.dumps({"fk_error_mm": model.fk_error_mm}))
        try:
            partial.rename(path)
        except OSError:  # another process wrote the same FK first
            shutil.rmtree(partial, ignore_errors=True)


def train_geort(
    hand: Hand,
    human_tips: np.ndarray,
    config: GeoRTConfig = GeoRTConfig(),
    samples: JointSamples | None = None,
    progress: bool = True,
    on_step: Callable[[int, GeoRT], None] | None = None,
    fk_dir: str | Path | None = None,
) -> GeoRT:
    """Train GeoRT for `hand` on human fingertips (N, 5, 3) in the shared wrist frame (metres).

    `samples` are the uniform joint samples for the neural FK and the Chamfer targets; by default the
    hand's cached `sample_table(hand, "uniform", n=config.fk_samples, seed=config.fk_seed)`. With `fk_dir`
    the neural FK is fitted once per hand and FK settings and reused from there. The same config and data
    give the same model. `on_step(step, model)` runs after each IK step.
    """
    human = checked("the human fingertips", human_tips, (None, len(FINGERS), 3))
    model = GeoRT.for_hand(hand, config).to(config.device)
    if samples is None:
        from lerobot_anydexrt.hands.tables import sample_table

        samples = sample_table(hand, sampler="uniform", n=config.fk_samples, seed=config.fk_seed)
    tips = checked("the joint samples' tips", samples.tips, (None, len(model.fingers), 3))
    as_tensor = lambda a: torch.as_tensor(a, dtype=torch.float32, device=config.device)  # noqa: E731
    start = time.perf_counter()
    _neural_fk(model, hand, config, samples, None if fk_dir is None else Path(fk_dir), progress)
    fk_done = time.perf_counter()
    frames = human[:, : len(model.fingers)]
    points = as_tensor(resample_human(frames, config.human_points, np.random.default_rng(config.seed)))
    gen = torch.Generator(device=config.device).manual_seed(config.seed)
    robot = as_tensor(tips).transpose(0, 1)  # (F, M, 3)
    _fit_ik(model, as_tensor(frames), points, robot, config, gen, progress, on_step)
    model.train_seconds = {"fk": fk_done - start, "ik": time.perf_counter() - fk_done}
    if not all(math.isfinite(v) for v in model.history["total"]):
        raise AnyDexRTError("GeoRT training diverged (non-finite loss); check the human data is in metres.")
    return model.eval()
