"""The retargeters the benchmark compares, behind one interface: fit on a training set, then retarget.

Each `Method` fits a `Fitted` for a hand from a `TrainingSet` (the optimisation baselines fit nothing:
they are configured from the hand model). A `Fitted` offers what the metrics need:

- `retarget(x (N, 5, 3), state | None) -> q (N, D)` (or `(q, state)`): the offline protocol the
  perturbation metrics score (each row solved on its own; a perturbed row continues from its sample's
  state: the solution, and AnyDexRT's contact state too);
- `step(tips (5, 3)) -> q (D,)` and `reset()`: the stateful per-frame call a teleoperation loop makes,
  which Table 2 times;
- `map_fingertips(x) -> (..., F, 3)` or None: the method's mapped fingertips before any solver (its
  mapper level); the optimisers have no mapper.

What each method asks a user to set (Table 2) is listed apart, in `bench/hyperparameters.py`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from lerobot_anydexrt.baselines.geort import GeoRTConfig, train_geort
from lerobot_anydexrt.baselines.optimization import OptimizationRetargeter
from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.retargeter import Retargeter
from lerobot_anydexrt.retarget.training import TrainConfig, train

if TYPE_CHECKING:
    from lerobot_anydexrt.bench.protocol import TrainingSet
    from lerobot_anydexrt.bench.sizes import BenchSize
    from lerobot_anydexrt.hands.model import HandModel
    from lerobot_anydexrt.retarget.retargeter import Retargeter


@dataclass
class Fitted:
    """One method fitted for one hand (see the module docstring)."""

    retarget: Callable[[np.ndarray, Any], Any]
    step: Callable[[np.ndarray], np.ndarray]
    reset: Callable[[], None]
    map_fingertips: Callable[[np.ndarray], np.ndarray] | None
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class FitContext:
    """What the fits of one run share: the training device, and AnyDexRT's solver and pinch templates per hand.

    Only training runs on `device`: every fitted method is evaluated and timed on the CPU (Table 2 is
    batch 1, one thread), so a GPU shortens the study without changing what its speed rows measure.
    """

    device: str = "cpu"
    runtimes: dict[str, Retargeter] = field(default_factory=dict)


@dataclass(frozen=True)
class Method:
    """A registered retargeter: how to fit it (what it costs a user to tune: `bench/hyperparameters.py`)."""

    name: str
    label: str
    stochastic: bool  # its result depends on a training seed
    fit: Callable[..., Fitted]  # (hand, data, seed, size, context, **options) -> Fitted


def _anydexrt_runtime(trained: Any, hand: HandModel, context: FitContext) -> Retargeter:
    """`Retargeter.from_trained`, reusing the hand's pinch templates after the first fit (they depend on the
    hand's sample table only, and building them costs seconds per hand)."""
    first = context.runtimes.get(hand.name)
    if first is None:
        first = context.runtimes[hand.name] = Retargeter.from_trained(trained, hand)
        return first
    return Retargeter.from_trained(trained, hand, templates=first.templates)


def train_anydexrt(
    hand: HandModel, data: TrainingSet, seed: int, size: BenchSize, context: FitContext, **train_options: Any
) -> tuple[Retargeter, dict[str, Any]]:
    """AnyDexRT trained with its default settings for `size.anydexrt_steps` steps, as a runtime `Retargeter`,
    and its training info; `train_options` go to `TrainConfig` (the ablation's `ablate` / `full_chamfer`)."""
    base = TrainConfig()
    points = math.ceil(size.anydexrt_steps / base.epochs) * base.batch_size
    config = TrainConfig(seed=seed, points_per_epoch=points, progress=False, device=context.device, **train_options)
    trained = train(
        hand, data.human, None if "anchor" in config.ablate else data.anchors, config, contact_data=data.contact
    )
    info = {"train_seconds": trained.train_seconds, "steps": config.total_steps, "final_losses": trained.history[-1]}
    return _anydexrt_runtime(trained, hand, context), info


def fit_anydexrt(
    hand: HandModel, data: TrainingSet, seed: int, size: BenchSize, context: FitContext, **train_options: Any
) -> Fitted:
    """`train_anydexrt` behind the `Fitted` interface."""
    runtime, info = train_anydexrt(hand, data, seed, size, context, **train_options)
    return Fitted(runtime.step_batch, runtime.retarget, runtime.reset, runtime.map_fingertips, info)


def fit_geort(hand: HandModel, data: TrainingSet, seed: int, size: BenchSize, context: FitContext) -> Fitted:
    """Train the GeoRT re-implementation on the raw training fingertips; its neural FK is fitted once per
    hand (as GeoRT does) and shared by every seed and task through the cache directory."""
    from lerobot_anydexrt.settings import cache_dir

    config = GeoRTConfig(
        steps=size.geort_steps,
        batch=size.geort_batch,
        fk_epochs=size.geort_fk_epochs,
        fk_samples=size.geort_fk_samples,
        seed=seed,
        device=context.device,
    )
    model = train_geort(hand, data.human.fingertips, config, progress=False, fk_dir=cache_dir() / "geort_fk").cpu()
    info = {
        "train_seconds": float(sum(model.train_seconds.values())),
        "steps": config.steps,
        "fk_error_mm": model.fk_error_mm,
    }
    return Fitted(model.retarget, lambda tips: model.retarget(tips[None])[0], lambda: None, model.map_fingertips, info)


def _fit_optimizer(kind: str) -> Callable[..., Fitted]:
    def fit(hand: HandModel, data: TrainingSet, seed: int, size: BenchSize, context: FitContext) -> Fitted:
        """dex-retargeting configured from the hand: offline protocol for the metrics, teleop settings timed."""
        offline = OptimizationRetargeter(hand, kind, offline=True)
        teleop = OptimizationRetargeter(hand, kind, offline=False)
        info = {"scaling_factor": offline.config["scaling_factor"]}
        return Fitted(offline.retarget, teleop.step, teleop.seq.reset, None, info)

    return fit


METHODS: dict[str, Method] = {
    m.name: m
    for m in (
        Method("anydexrt", "AnyDexRT", True, fit_anydexrt),
        Method("geort", "GeoRT", True, fit_geort),
        Method("optimization-vector", "Optimization (vector)", False, _fit_optimizer("vector")),
        Method("dexpilot", "DexPilot", False, _fit_optimizer("dexpilot")),
    )
}


def method(name: str) -> Method:
    """The registered method `name`, or an error listing them."""
    if name not in METHODS:
        raise AnyDexRTError(f"Unknown method {name!r}; choose from {', '.join(METHODS)}.")
    return METHODS[name]
