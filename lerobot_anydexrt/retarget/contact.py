"""Contact refinement: pull a pinching pair's mapped fingertip targets onto a pinch the robot can make.

Stage between the mapper and the solver (targets in, targets out): for each thumb-finger pair the
contact classifier scores, a weight `w` grows from 0 to 1 as the score rises through `low`..`high`
(smoothstep), and the pair's targets move by `w` toward a closed robot pinch:

    contact  = blended pinch templates nearest to (mapped thumb, mapped finger)   (`PinchTemplates`)
    thumb'   = thumb  + w * (contact_thumb  + follow * (mid - contact_mid) - thumb)
    finger'  = finger + w * (contact_finger + follow * (mid - contact_mid) - finger)

`mid` is the mapped pair's midpoint and `contact_mid` the templates'. Both targets of a pinching pair
get the same shift, so their gap is the templates' (closed) while `follow` of the pair's motion is
passed on: a pair that rolls or slides moves the robot contact the same way instead of freezing on
a template. The solver then follows the targets like any others. A second pinching finger (a tripod)
is pulled onto the refined thumb target.

Hysteresis (`ContactState`, the stateful runtime only): the weight may change by at most
`max_weight_step` per frame, so entering or leaving a pinch takes several frames and the joint step
stays below the teleop's rate limit; `retarget_batch` (independent frames) uses the weight as is.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.retarget.pinch_templates import PinchTemplates

# Inverse-distance blend of the nearest templates: a template this close counts as this close.
_MIN_SQ_DIST = 1e-10


@dataclass(frozen=True)
class ContactConfig:
    """Contact refinement settings (stored in the artifact manifest)."""

    low: float = 0.5  # classifier score at which a pair starts to be pulled closed
    high: float = 0.8  # score at which it is fully closed
    follow: float = 0.0  # fraction of the mapped pair's motion passed on to the robot contact (closure vs motion)
    neighbours: int = 4  # pinch templates blended into the contact
    max_weight_step: float = 0.15  # per frame, stateful runtime only

    def __post_init__(self) -> None:
        if not (0.0 <= self.low < self.high <= 1.0 and 0.0 <= self.follow <= 1.0 and self.neighbours >= 1):
            raise AnyDexRTError(
                "The contact refinement needs 0 <= low < high <= 1, follow in [0, 1] and at least one neighbour, "
                f"got low={self.low}, high={self.high}, follow={self.follow}, neighbours={self.neighbours}."
            )
        if not 0.0 < self.max_weight_step <= 1.0:
            raise AnyDexRTError(f"The contact weight step must lie in (0, 1], got {self.max_weight_step}.")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ContactConfig:
        return cls(**data)


def contact_weights(scores: np.ndarray, config: ContactConfig) -> np.ndarray:
    """Pull weight in [0, 1] per pair (..., P) from classifier scores (..., P): smoothstep over low..high."""
    t = np.clip((np.asarray(scores, dtype=np.float64) - config.low) / (config.high - config.low), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


class ContactRefinement:
    """Refines mapped targets (N, F, 3) of the pairs that pinch, given pull weights (N, F - 1)."""

    def __init__(self, templates: PinchTemplates, config: ContactConfig | None = None):
        self.templates = templates
        self.config = config or ContactConfig()

    def _contact(self, pair_index: int, thumb: np.ndarray, finger: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Blended template thumb and finger tips (n, 3) nearest to the mapped pair (n, 3) each."""
        pair = self.templates.pairs[pair_index]
        dist, rows = pair.nearest(np.concatenate([thumb, finger], axis=-1), self.config.neighbours)
        weight = 1.0 / (dist + _MIN_SQ_DIST)
        weight /= weight.sum(-1, keepdims=True)
        tips = np.einsum("nk,nkc->nc", weight, pair.tips[rows])
        return tips[:, :3], tips[:, 3:]

    def refine(self, targets: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Targets (N, F, 3) with each pair pulled closed by its weight (N, F - 1); the thumb follows the
        pair with the largest weight, other pulled fingers close onto the refined thumb."""
        out = np.array(targets, dtype=np.float64, copy=True)
        weights = np.asarray(weights, dtype=np.float64)
        active = np.flatnonzero(weights.max(-1) > 0)
        if len(active) == 0:
            return out
        best = weights[active].argmax(-1)
        follow = self.config.follow
        for p in np.unique(best):
            rows = active[best == p]
            pair = self.templates.pairs[p]
            if len(pair.q) == 0:
                continue
            f = pair.finger
            thumb, finger = out[rows, 0], out[rows, f]
            c_thumb, c_finger = self._contact(p, thumb, finger)
            shift = follow * ((thumb + finger) - (c_thumb + c_finger)) / 2
            w = weights[rows, p][:, None]
            out[rows, 0] = thumb + w * (c_thumb + shift - thumb)
            out[rows, f] = finger + w * (c_finger + shift - finger)
            for other in range(weights.shape[-1]):  # tripods: further pulled fingers close on the thumb
                if other == p:
                    continue
                g = self.templates.pairs[other].finger
                w_other = weights[rows, other][:, None]
                out[rows, g] += w_other * (out[rows, 0] - out[rows, g])
        return out


class ContactState:
    """The stateful runtime's pull weights: the batch weights, changed by at most `max_weight_step` per frame."""

    def __init__(self, n_pairs: int, config: ContactConfig):
        self.config = config
        self.weights = np.zeros(n_pairs)

    def reset(self) -> None:
        self.weights[:] = 0.0

    def step(self, scores: np.ndarray) -> np.ndarray:
        step = self.config.max_weight_step
        target = contact_weights(scores, self.config)
        self.weights = self.weights + np.clip(target - self.weights, -step, step)
        return self.weights
