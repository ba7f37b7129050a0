from __future__ import annotations

import dataclasses

from lerobot_anydexrt.bench.hyperparameters import PER_HAND, TUNED, hyperparameters
from lerobot_anydexrt.bench.methods import METHODS
from lerobot_anydexrt.retarget.contact import ContactConfig
from lerobot_anydexrt.retarget.solver import SolverConfig
from lerobot_anydexrt.retarget.training import TrainConfig, TrainingConstants


def test_every_benchmarked_method_lists_its_settings():
    assert set(PER_HAND) == set(TUNED) == set(METHODS)
    for name in METHODS:
        assert hyperparameters(name) == PER_HAND[name] + TUNED[name]
        assert len(set(hyperparameters(name))) == len(hyperparameters(name))


def test_anydexrt_counts_settings_that_exist():
    # A renamed or removed setting would leave Table 2 counting a name the package no longer has.
    configs = (TrainConfig, TrainingConstants, ContactConfig, SolverConfig)
    settings = {f.name for config in configs for f in dataclasses.fields(config)}
    assert set(TUNED["anydexrt"]) <= settings
    assert PER_HAND["anydexrt"] == ()  # nothing to set for a new hand beyond its spec
