"""A small untrained (random-weight) retargeter for mechanics tests: real hand, real solver, no training."""

from __future__ import annotations

import numpy as np
import torch


def untrained_retargeter(hand_name: str = "wuji", table_n: int = 20_000, with_contact: bool = True):
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.hands.tables import sample_table
    from lerobot_anydexrt.retarget import Retargeter
    from lerobot_anydexrt.retarget.mlp import ContactClassifier, FingertipMapper
    from lerobot_anydexrt.retarget.normalization import Normalizer
    from lerobot_anydexrt.retarget.training import TrainConfig, TrainedRetargeter

    hand = load_hand(hand_name)
    n_f = len(hand.fingers)
    gen = torch.Generator().manual_seed(0)
    robot = Normalizer.fit(sample_table(hand, n=table_n, seed=0).tips)
    human = Normalizer(center=np.linspace([0.02, 0.05, 0.12], [0.02, -0.05, 0.12], n_f), scale=np.full(n_f, 0.05))
    trained = TrainedRetargeter(
        hand_name=hand.name,
        fingers=hand.fingers,
        mapper=FingertipMapper(n_f, gen),
        contact=ContactClassifier(n_f - 1, gen) if with_contact else None,
        human_norm=human,
        robot_norm=robot,
        config=TrainConfig(robot_table_size=table_n, progress=False),
        history=[{"epoch": 1, "total": 1.0}],
    )
    return Retargeter.from_trained(trained, hand), trained


def human_frames(n: int, seed: int = 0) -> np.ndarray:
    """Plausible human fingertips (n, 5, 3) in the wrist frame, metres."""
    rng = np.random.default_rng(seed)
    base = np.array(
        [[0.03, 0.06, 0.08], [0.01, 0.03, 0.17], [0.01, 0.0, 0.18], [0.01, -0.02, 0.17], [0.01, -0.04, 0.15]]
    )
    return base + rng.normal(scale=0.01, size=(n, 5, 3))


def wuji_pinch_setup():
    """Wuji, a solver over a 20k sample table and its pinch templates (seconds, for module fixtures)."""
    from lerobot_anydexrt.hands import load_hand
    from lerobot_anydexrt.hands.tables import sample_table
    from lerobot_anydexrt.retarget.pinch_templates import PinchTemplates
    from lerobot_anydexrt.retarget.solver import FingerSolver

    hand = load_hand("wuji")
    table = sample_table(hand, n=20_000, seed=0)
    solver = FingerSolver(hand, table.q, table.tips, table_frames=table.frames)
    return hand, solver, PinchTemplates.build(solver, n_seeds=32)
