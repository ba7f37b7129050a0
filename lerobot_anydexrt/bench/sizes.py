"""How big one benchmark run is: the full study, `--quick`, or a smoke test, all on the same code path.

A size only changes how much data, how many seeds and how many optimiser steps each stage uses; the
protocol, methods and metrics are the same for every size, so a quick run is a smaller sample of the
full one rather than a different benchmark. The size's fingerprint is part of every cache key, so
results of different sizes never mix.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, replace


@dataclass(frozen=True)
class BenchSize:
    """Every quantity that sets a run's cost (see `FULL` for the meaning of each field)."""

    name: str
    seeds: int  # training seeds of the stochastic methods (Table 1, stability)
    train_frames: int  # free-motion glove frames of the training operator
    contact_poses: int  # labelled pinch / non-pinch poses for the contact classifier
    held_out: int  # held-out simulated operators (other hand sizes), each with its own glove session
    eval_frames: int  # frames per held-out operator scored by GMC / LMC
    n_dirs: int  # random perturbation directions per frame and finger
    pinch_frames: int  # labelled pinch-set poses per held-out operator
    latency_frames: int  # frames timed one by one for Table 2
    anydexrt_steps: int  # Adam steps of AnyDexRT's mapper
    geort_steps: int  # AdamW steps of GeoRT's IK
    geort_batch: int  # human points per finger per GeoRT step (its paper: 2048)
    geort_fk_epochs: int  # passes of GeoRT's neural FK over its joint samples (its recipe: 200, batch 256)
    geort_fk_samples: int  # uniform joint samples of GeoRT's neural FK
    rotations: tuple[float, ...]  # degrees about y (and about x and z when `rotation_axes` has them)
    rotation_axes: tuple[str, ...]
    ablation_seeds: int  # seeds of each Table 3 variant on Wuji (0: no ablation)
    real_hands: tuple[str, ...] | None  # hands of the real-data check (None: every benchmarked hand)
    stability_frames: int  # frames whose retargeted positions are compared over seeds
    cloud_frames: int  # frames drawn in the per-hand fingertip-cloud figure

    def fingerprint(self) -> str:
        """A short hash of everything but the name and the seed count (more seeds reuse fewer)."""
        data = {k: v for k, v in asdict(self).items() if k not in ("name", "seeds")}
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]

    def with_seeds(self, seeds: int) -> BenchSize:
        return replace(self, seeds=seeds)


# The study of the paper: 5 seeds. GeoRT's IK gets 300 of its schedule's 5000 steps (`GeoRTConfig.steps`): at
# ~0.45 s per step on one core the schedule would cost ~37 min per training and ~30 h for the study's ~46 GeoRT
# trainings; 300 steps keep the study near 2 h on 2 cores (docs/README.md). Its neural FK keeps GeoRT's 200
# epochs on 20k (not 100k) uniform samples, fitted once per hand. The calibration sweep is the paper's (about y).
FULL = BenchSize(
    name="full",
    seeds=5,
    train_frames=5000,
    contact_poses=2000,
    held_out=3,
    eval_frames=200,
    n_dirs=4,
    pinch_frames=200,
    latency_frames=300,
    anydexrt_steps=200,
    geort_steps=300,
    geort_batch=2048,
    geort_fk_epochs=200,
    geort_fk_samples=20_000,
    rotations=(-90.0, -45.0, 45.0, 90.0),
    rotation_axes=("y",),
    ablation_seeds=5,
    real_hands=None,
    stability_frames=200,
    cloud_frames=300,
)

# `anydexrt bench --quick`: every table and figure, at sizes that fit under 10 minutes on 2 cores (measured
# 10.0 min with 30 evaluation and 100 latency frames: trimmed to 24 and 60).
QUICK = BenchSize(
    name="quick",
    seeds=2,
    train_frames=2000,
    contact_poses=1000,
    held_out=2,
    eval_frames=24,
    n_dirs=2,
    pinch_frames=40,
    latency_frames=60,
    anydexrt_steps=60,
    geort_steps=100,
    geort_batch=512,
    geort_fk_epochs=20,
    geort_fk_samples=20_000,
    rotations=(-90.0, -45.0, 45.0, 90.0),
    rotation_axes=("y",),
    ablation_seeds=1,
    real_hands=("wuji",),
    stability_frames=30,
    cloud_frames=150,
)
