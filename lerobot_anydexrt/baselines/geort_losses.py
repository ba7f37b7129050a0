"""GeoRT's training objective: direction, Chamfer, curvature and pinch terms (from its paper).

Kept apart from the networks so each term can be checked on known maps. Every term works on
finger-major batches (F, B, 3) in metres, the shared wrist frame; the mapping is any callable
`map_fingers(x (F, B, 3)) -> robot tips (F, B, 3)` (GeoRT's f(x) = FK(IK(x))).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch
from scipy.spatial import cKDTree

DIRECTION_MIN_M = 0.001  # L_dir perturbation length range (GeoRT: 1-11 mm)
DIRECTION_MAX_M = 0.011
CURVATURE_STEP_M = 0.002  # L_curvature finite-difference step
PINCH_THRESHOLD_M = 0.015  # human thumb-finger distance that makes a pair a pinch


def _random_directions(shape: tuple[int, ...], generator: torch.Generator, device: str) -> torch.Tensor:
    d = torch.randn(*shape, 3, generator=generator, device=device)
    return d / torch.linalg.norm(d, dim=-1, keepdim=True).clamp_min(1e-12)


def pinch_frames(human: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Frames (P, F, 3) with some thumb-finger pair closer than the threshold, and that pair mask (P, F-1)."""
    close = torch.linalg.norm(human[:, 1:] - human[:, :1], dim=-1) < PINCH_THRESHOLD_M
    rows = close.any(dim=1)
    return human[rows], close[rows]


def _gather(points: torch.Tensor, index: np.ndarray) -> torch.Tensor:
    idx = torch.as_tensor(index, device=points.device)[..., None].expand(-1, -1, 3)
    return points.gather(1, idx)


def _two_way_chamfer(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """Two-way squared Chamfer distance between point sets a (F, B, 3) and b (F, R, 3), per finger.

    Nearest neighbours need no gradient, so a KD-tree finds them (a dense (F, B, R) distance matrix and
    its backward cost ~10x more on CPU) and the loss is the exact distance of each matched pair.
    """
    a_np, b_np = a.detach().cpu().double().numpy(), b.detach().cpu().double().numpy()
    to_b = np.stack([cKDTree(bf).query(af)[1] for af, bf in zip(a_np, b_np)])
    to_a = np.stack([cKDTree(af).query(bf)[1] for af, bf in zip(a_np, b_np)])
    forward = (a - _gather(b, to_b)).square().sum(-1).mean()
    backward = (_gather(a, to_a) - b).square().sum(-1).mean()
    return forward + backward


def geort_losses(
    map_fingers: Callable[[torch.Tensor], torch.Tensor],
    x: torch.Tensor,
    pinch_x: torch.Tensor,
    pinch_mask: torch.Tensor,
    robot_tips: torch.Tensor,
    generator: torch.Generator,
) -> dict[str, torch.Tensor]:
    """GeoRT's four loss terms for one batch, with all mappings in a single batched network call.

    x: human points, finger-major (F, B, 3), each finger drawn independently; pinch_x: whole human
    frames, finger-major (F, P, 3), with pinch_mask (P, F-1) marking the pinching pairs; robot_tips:
    robot fingertip samples (F, R, 3) for the Chamfer term.
    """
    n_f, batch, _ = x.shape
    device = str(x.device)
    length = DIRECTION_MIN_M + (DIRECTION_MAX_M - DIRECTION_MIN_M) * torch.rand(
        n_f, batch, 1, generator=generator, device=device
    )
    step = length * _random_directions((n_f, batch), generator, device)
    bend = CURVATURE_STEP_M * _random_directions((n_f, batch), generator, device)
    y = map_fingers(torch.cat([x, x + step, x + bend, x - bend, pinch_x], dim=1))
    y0, y_step, y_plus, y_minus, y_pinch = y.split([batch, batch, batch, batch, pinch_x.shape[1]], dim=1)

    direction = -torch.nn.functional.cosine_similarity(step, y_step - y0, dim=-1, eps=1e-12).mean()
    chamfer = _two_way_chamfer(y0, robot_tips)
    curvature = (y_plus + y_minus - 2.0 * y0).square().sum(-1).mean()
    pair_gap = (y_pinch[1:] - y_pinch[:1]).square().sum(-1).transpose(0, 1)  # (P, F-1)
    pinch = (pair_gap * pinch_mask).sum() / pinch_mask.sum().clamp_min(1)
    return {"direction": direction, "chamfer": chamfer, "curvature": curvature, "pinch": pinch}
