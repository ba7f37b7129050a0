"""Contact refinement: pull a pinching pair's mapped fingertip targets onto a pinch the robot can make.

Stage between the mapper and the solver (targets in, targets out): for each thumb-finger pair the
contact classifier scores, a weight `w` grows from 0 to 1 as the score rises through `low`..`high`
(smoothstep) and falls back to 0 as the human pair's gap grows through `open_gap_m`..`far_gap_m` (fingers
centimetres apart never close, whatever a classifier fooled by an unfamiliar hand says); a pair the glove
reads touching (`touch_gap_m`..`touch_fade_m`) is pulled whatever the classifier says, for the same reason
the other way round. The pair's targets move by `w` toward a closed robot pinch around the mapped pair's
midpoint `mid`:

    contact   = blended pinch templates nearest to (mapped thumb, mapped finger, their open frames)
    offsets   = contact tips - mid, smoothed from frame to frame
    thumb'    = thumb  + w * (mid + offset_thumb  - thumb)
    finger'   = finger + w * (mid + offset_finger - finger)

The template look-up weighs how far a template turns the two tips' frames from the open solution (the
solver's table samples nearest to the mapped targets) besides where its tips are: among closed pinches
near the mapped pair it takes one that turns the fingertips least, so a motion inside the pinch reads in
the tip's own frame as it did outside it (`frame_weight_m`).

So a fully pulled pair is closed on every frame (its gap is the templates'), and it moves with the
operator's fingers at once: one finger moving a few mm moves the pair's midpoint, hence both robot tips,
by half of it; rolling or sliding the pair moves them the same way. Only where the contact settles on
the robot's pinch region (the offsets) is smoothed. The thumb closes on one partner: the most pulled pair, and
among pairs pulled alike the one the classifier scores highest, kept while another scores less than
`partner_margin` above it (`next_partner`). A further pulled finger (a tripod) goes where its own pair's
templates put it with the thumb where the contact has it (those whose thumb tip is nearest), by a smoothed
offset from its own target, so its own motion passes on whole too.

State from frame to frame (`next_weights`, `next_offsets`, `next_partner`; `ContactState` in the runtime, a
`retargeter.BatchState` row in the batch protocol): the weights and the offsets move `smoothing` of the way
to this frame's, the weights by at most `max_weight_step` (entering or leaving a pinch takes several
frames; the joint step stays below the teleop's rate limit). A pair pulled for the first time (or a thumb
that changes partner) takes this frame's offsets. Without a previous frame (a frame held still) both
are this frame's values.

The other way round (`hold_open`, every frame): a finger whose human pair the glove reads open (its gap past
open_gap_m..far_gap_m) is moved away from the thumb's target until the pair is `hold_open_m` apart, so neither the
mapper nor a partial pull closes on the robot a pair the operator holds centimetres apart.

After the solver (`PinchTracker.follow`, `ik_steps`): a damped least-squares step on the thumb's and each pulled
finger's own joints (`FingerSolver.own_step`, the solver's optional IK step) toward its refined target, scaled by
its pull, where the table's samples leave a refined target (a pair closing) a millimetre or so off.
The same kind of step holds a held-open pair open on the robot (`PinchTracker.keep_open`), where the solved
finger lands inside the floor its target was held to.

Tracking (`PinchTracker.track`, the retargeter's `contact_mode = "track"`): after the solver, a few damped
Gauss-Newton steps on the pulled pairs' own joints close each pair exactly about the refined targets'
midpoint, where the solver's per-finger search leaves a gap of a few millimetres.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from pykdtree.kdtree import KDTree

from lerobot_anydexrt.errors import AnyDexRTError
from lerobot_anydexrt.hands.finger_fk import FingerKinematics
from lerobot_anydexrt.retarget.pinch_templates import PinchTemplates
from lerobot_anydexrt.retarget.solver import FingerSolver, damped_step

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

# Inverse-distance blend of the nearest templates: a template this close counts as this close.
_MIN_SQ_DIST = 1e-10
# Settings older artifacts may store that no longer exist (`follow`: the contact now always follows the pair).
_REMOVED_SETTINGS = ("follow",)
# The smallest change of a pull weight per frame (below it, the weight takes its target).
MIN_WEIGHT_STEP = 0.01
# Pairs pulled within this of the most pulled one tie for the thumb (the classifier's score picks among them).
PARTNER_TIE = MIN_WEIGHT_STEP
# A held-open pair whose targets are fewer floors apart than this is checked on the solved tips (`keep_open`).
_CHECK_FLOORS = 2.0


@dataclass(frozen=True)
class ContactConfig:
    """Contact refinement settings (stored in the artifact manifest)."""

    low: float = 0.2  # classifier score at which a pair starts to be pulled closed
    high: float = 0.5  # score at which it is fully closed
    open_gap_m: float = 0.025  # a human pair (glove tips, training-hand size) farther apart is pulled less ...
    far_gap_m: float = 0.032  # ... and from here on not at all, whatever the classifier says
    touch_gap_m: float = 0.010  # a human pair this close is pulled fully, whatever the classifier says ...
    touch_fade_m: float = 0.012  # ... and from here on only as the classifier says (0: no touch rule)
    hold_open_m: float = 0.012  # a robot pair the glove reads open (past open_gap_m..far_gap_m) is kept this far apart
    neighbours: int = 4  # pinch templates blended into the contact
    frame_weight_m: float = 0.05  # template look-up: metres a unit of tip-frame axis difference counts as
    smoothing: float = 0.2  # per frame, fraction of the way the weights and the contact offsets move to this frame's
    max_weight_step: float = 0.15  # per frame, the most a weight changes
    partner_margin: float = 0.3  # score by which another tied pair must beat the thumb's partner to take the thumb
    contact_gain: float = 0.3  # tracking: weight of the contact point's term against the closed gap's (lambda)
    ik_steps: int = 1  # damped least-squares steps after the solver (pulled fingers in, held-open ones out; 0: none)
    track_steps: int = 3  # tracking: damped Gauss-Newton steps per pinching frame
    track_from: float = 0.5  # tracking: pairs pulled by at most this weight are left to the refined targets
    warm_start: bool = False  # tracking, batch protocol: start from q_init (the stateful runtime always continues)

    def __post_init__(self) -> None:
        if not (0.0 <= self.low < self.high <= 1.0 and self.neighbours >= 1 and self.frame_weight_m >= 0):
            raise AnyDexRTError(
                "The contact refinement needs 0 <= low < high <= 1, at least one neighbour and a frame weight >= 0, "
                f"got low={self.low}, high={self.high}, neighbours={self.neighbours}, "
                f"frame_weight_m={self.frame_weight_m}."
            )
        if not 0.0 < self.open_gap_m < self.far_gap_m:
            raise AnyDexRTError(
                f"The contact gaps need 0 < open_gap_m < far_gap_m, got {self.open_gap_m} and {self.far_gap_m}."
            )
        if self.touch_fade_m != 0 and not 0.0 <= self.touch_gap_m < self.touch_fade_m <= self.open_gap_m:
            raise AnyDexRTError(
                "The touch rule needs 0 <= touch_gap_m < touch_fade_m <= open_gap_m (touch_fade_m = 0 switches it "
                f"off), got {self.touch_gap_m}, {self.touch_fade_m} and {self.open_gap_m}."
            )
        if self.hold_open_m < 0:
            raise AnyDexRTError(f"hold_open_m is a distance >= 0 (0: off), got {self.hold_open_m}.")
        if self.contact_gain < 0 or self.track_steps < 1 or not 0.0 <= self.track_from < 1.0 or self.ik_steps < 0:
            raise AnyDexRTError(
                "The pinch tracking needs a contact gain >= 0, at least one step, track_from in [0, 1) and ik_steps "
                f">= 0, got {self.contact_gain}, {self.track_steps}, {self.track_from} and {self.ik_steps}."
            )
        if not (0.0 < self.max_weight_step <= 1.0 and 0.0 < self.smoothing <= 1.0 and self.partner_margin >= 0):
            raise AnyDexRTError(
                "The contact weight step and smoothing must lie in (0, 1] and the partner margin be >= 0, "
                f"got {self.max_weight_step}, {self.smoothing} and {self.partner_margin}."
            )

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> ContactConfig:
        """The settings an artifact stored; settings this package no longer has are dropped."""
        return cls(**{k: v for k, v in data.items() if k not in _REMOVED_SETTINGS})


def _smoothstep(t: np.ndarray) -> np.ndarray:
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def release(gaps: np.ndarray, config: ContactConfig) -> np.ndarray:
    """How far (0..1, smoothstep) each human pair's gap (...) in metres is past open_gap_m toward far_gap_m: the
    pull fades out by it, and the hold-open floor grows by it."""
    past = np.asarray(gaps, dtype=np.float64) - config.open_gap_m
    return _smoothstep(past / (config.far_gap_m - config.open_gap_m))


def contact_weights(scores: np.ndarray, gaps: np.ndarray, config: ContactConfig) -> np.ndarray:
    """Pull weight in [0, 1] per pair (..., P) from classifier scores and the human pairs' gaps in metres
    (..., P): smoothstep over low..high of the score, raised to one fading out over touch_gap_m..touch_fade_m
    of the gap (a touching pair closes though a classifier fooled by an unfamiliar hand misses it), times one
    fading out over open_gap_m..far_gap_m (nor does it close a pair whose fingers are centimetres apart)."""
    gaps = np.asarray(gaps, dtype=np.float64)
    score = _smoothstep((np.asarray(scores, dtype=np.float64) - config.low) / (config.high - config.low))
    if config.touch_fade_m > 0:
        touch = 1.0 - _smoothstep((gaps - config.touch_gap_m) / (config.touch_fade_m - config.touch_gap_m))
        score = np.maximum(score, touch)
    return score * (1.0 - release(gaps, config))


def hold_open(targets: np.ndarray, gaps: np.ndarray, config: ContactConfig) -> np.ndarray:
    """Targets (..., F, 3) with each finger moved away from the thumb, along the pair's own direction, to at least
    `hold_open_m` times the release of its human pair's gap (..., F - 1) over open_gap_m..far_gap_m: a pair the glove
    reads centimetres apart does not close on the robot, whether the mapper or a partial pull brought it there."""
    if config.hold_open_m == 0:
        return targets
    gaps = np.asarray(gaps, dtype=np.float64)
    between = targets[..., 1:, :] - targets[..., :1, :]
    square = np.einsum("...i,...i->...", between, between)
    if not ((square < config.hold_open_m**2) & (gaps > config.open_gap_m)).any():  # the hot path: none to hold
        return targets
    distance = np.sqrt(square)
    short = release(gaps, config) * config.hold_open_m - distance
    if not (short > 0).any():
        return targets
    push = np.where(short > 0, short / np.maximum(distance, 1e-9), 0.0)  # coincident tips: no direction, no push
    out = np.array(targets, dtype=np.float64, copy=True)
    out[..., 1:, :] += push[..., None] * between
    return out


def human_gaps(tips: np.ndarray, n_fingers: int, scale: float = 1.0) -> np.ndarray:
    """Thumb-finger distances (..., F - 1) of human tips (..., 5, 3), times `scale` (the operator's size match)."""
    return scale * np.linalg.norm(tips[..., 1:n_fingers, :] - tips[..., :1, :], axis=-1)


def next_weights(
    previous: np.ndarray | None, scores: np.ndarray, gaps: np.ndarray, config: ContactConfig
) -> np.ndarray:
    """Pull weights (..., P) one frame on from `previous` (None: a held frame, this frame's own weights):
    `smoothing` of the way to this frame's, by at least MIN_WEIGHT_STEP (a weight reaches 0 and the hot path
    skips the refinement again) and at most `max_weight_step`."""
    target = contact_weights(scores, gaps, config)
    if previous is None:
        return target
    gap = target - previous
    step = np.clip(config.smoothing * np.abs(gap), MIN_WEIGHT_STEP, config.max_weight_step)
    return previous + np.sign(gap) * np.minimum(step, np.abs(gap))


def _partner(weights: np.ndarray) -> np.ndarray:
    """The thumb's partner per row (...,) from weights alone: the most pulled pair, -1 where no pair is pulled."""
    return np.where(weights.max(-1) > 0, weights.argmax(-1), -1)


def next_partner(previous: np.ndarray | None, weights: np.ndarray, scores: np.ndarray, margin: float) -> np.ndarray:
    """The thumb's partner per row (...,), -1 where no pair is pulled: among the pairs pulled as much as the most
    pulled one (within PARTNER_TIE), the one the classifier scores highest; the `previous` partner (None: none)
    stays while it is among them and scores within `margin` of that one (a partner following the score frame by
    frame would make the thumb jump between fingers whenever two scores are close)."""
    weights = np.asarray(weights, dtype=np.float64)
    top = weights >= weights.max(-1, keepdims=True) - PARTNER_TIE
    ranked = np.where(top, np.asarray(scores, dtype=np.float64), -np.inf)
    best = ranked.argmax(-1)
    if previous is not None:
        previous = np.asarray(previous)
        index = np.clip(previous, 0, None)[..., None]
        kept = (
            (previous >= 0)
            & np.take_along_axis(top, index, -1)[..., 0]
            & (np.take_along_axis(ranked, index, -1)[..., 0] >= ranked.max(-1) - margin)
        )
        best = np.where(kept, previous, best)
    return np.where(weights.max(-1) > 0, best, -1)


def next_offsets(
    previous: np.ndarray | None,
    previous_weights: np.ndarray | None,
    now: np.ndarray,
    weights: np.ndarray,
    smoothing: float,
    previous_partner: np.ndarray | None = None,
    partner: np.ndarray | None = None,
) -> np.ndarray:
    """Contact offsets (..., F, 3) one frame on: `smoothing` of the way from `previous` to this frame's `now`,
    except for the tips of pairs pulled for the first time, and for a whole row whose thumb changes partner,
    which take `now` (an offset is relative to its pair: blending two pairs' offsets would jump). The partners
    (...,) of the previous frame and this one come from their weights when not given."""
    if previous is None or previous_weights is None:
        return now
    if previous_partner is None:
        previous_partner = _partner(previous_weights)
    changed = previous_partner != (_partner(weights) if partner is None else partner)
    fresh = np.concatenate([changed[..., None], ~(previous_weights > 0) | changed[..., None]], axis=-1)
    return np.where(fresh[..., None], now, previous + smoothing * (now - previous))


class ContactRefinement:
    """Refines mapped targets (N, F, 3) of the pairs that pinch, given pull weights (N, F - 1): this frame's
    contact offsets (`offsets`), then the targets from (smoothed) offsets (`apply`).

    `solver` gives the open solution's tip frames (it must hold its table's frames); `template_axes` are
    `templates.axes(...)`, computed here when not given (one FK call over every template)."""

    def __init__(
        self,
        templates: PinchTemplates,
        solver: FingerSolver,
        config: ContactConfig | None = None,
        template_axes: list[np.ndarray] | None = None,
    ):
        self.templates = templates
        self.solver = solver
        self.config = config or ContactConfig()
        axes = template_axes if template_axes is not None else templates.axes(solver.hand, solver.neutral)
        weight = self.config.frame_weight_m
        self._index = [
            KDTree(np.ascontiguousarray(np.concatenate([p.tips, weight * a], axis=-1))) if len(p.q) else None
            for p, a in zip(templates.pairs, axes)
        ]
        self._thumb_index = [KDTree(np.ascontiguousarray(p.tips[:, :3])) if len(p.q) else None for p in templates.pairs]
        self._has_templates = np.array([len(p.q) > 0 for p in templates.pairs])  # only these can take the thumb

    def _blend(self, pair_index: int, tree: KDTree, key: np.ndarray) -> np.ndarray:
        """Inverse-distance blend of the pair's template tips (n, 6) nearest to keys (n, K) in `tree`."""
        pair = self.templates.pairs[pair_index]
        k = min(self.config.neighbours, len(pair.q))
        dist, rows = tree.query(np.ascontiguousarray(key), k=k, sqr_dists=True)
        weight = 1.0 / (dist.reshape(len(key), k) + _MIN_SQ_DIST)
        weight /= weight.sum(-1, keepdims=True)
        return np.einsum("nk,nkc->nc", weight, pair.tips[rows.astype(np.intp).reshape(len(key), k)])

    def _contact(
        self, pair_index: int, thumb: np.ndarray, finger: np.ndarray, axes: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Blended template thumb and finger tips (n, 3) nearest to the mapped pair (n, 3) each and the open
        solution's thumb and finger axes (n, 12)."""
        key = np.concatenate([thumb, finger, self.config.frame_weight_m * axes], axis=-1)
        tips = self._blend(pair_index, self._index[pair_index], key)
        return tips[:, :3], tips[:, 3:]

    def _partners(self, weights: np.ndarray, partner: np.ndarray | None) -> list[tuple[int, np.ndarray]]:
        """(pair, rows) for each pair that is the thumb's partner (N,) on some rows (from the weights when None)
        and has templates."""
        partner = _partner(weights) if partner is None else np.asarray(partner)
        return [
            (p, np.flatnonzero(partner == p))
            for p in np.unique(partner[partner >= 0])
            if len(self.templates.pairs[p].q)
        ]

    def offsets(self, targets: np.ndarray, weights: np.ndarray, partner: np.ndarray | None = None) -> np.ndarray:
        """This frame's contact offsets (N, F, 3): the thumb and its partner's (N,; the most pulled pair when None)
        blended template tips minus the
        mapped pair's midpoint; for further pulled fingers (a tripod), where their own pair's templates nearest
        to the contact's thumb tip put them, minus their own target; zero elsewhere."""
        out = np.zeros_like(targets, dtype=np.float64)
        for p, rows in self._partners(weights, partner):
            f = self.templates.pairs[p].finger
            thumb, finger = targets[rows, 0], targets[rows, f]
            open_axes = self.solver.nearest_axes(targets[rows])
            c_thumb, c_finger = self._contact(p, thumb, finger, np.concatenate([open_axes[:, 0], open_axes[:, f]], -1))
            mid = (thumb + finger) / 2
            out[rows, 0], out[rows, f] = c_thumb - mid, c_finger - mid
            for other in range(weights.shape[-1]):
                pulled = weights[rows, other] > 0  # only a pulled finger's offset is ever applied
                if other != p and self._thumb_index[other] is not None and pulled.any():
                    g, mine = self.templates.pairs[other].finger, rows[pulled]
                    out[mine, g] = (
                        self._blend(other, self._thumb_index[other], c_thumb[pulled])[:, 3:] - targets[mine, g]
                    )
        return out

    def apply(
        self, targets: np.ndarray, weights: np.ndarray, offsets: np.ndarray, partner: np.ndarray | None = None
    ) -> np.ndarray:
        """Targets (N, F, 3) with the thumb's partner pair (N,; the most pulled when None) moved by its weight
        (N, F - 1) onto the closed pinch its offsets (N, F, 3) give around the mapped pair's midpoint; further
        pulled fingers by their own offset."""
        out = np.array(targets, dtype=np.float64, copy=True)
        weights = np.asarray(weights, dtype=np.float64)
        for p, rows in self._partners(weights, partner):
            f = self.templates.pairs[p].finger
            thumb, finger = out[rows, 0], out[rows, f]
            mid = (thumb + finger) / 2
            w = weights[rows, p][:, None]
            out[rows, 0] = thumb + w * (mid + offsets[rows, 0] - thumb)
            out[rows, f] = finger + w * (mid + offsets[rows, f] - finger)
            for other in range(weights.shape[-1]):
                if other != p:
                    g = self.templates.pairs[other].finger
                    out[rows, g] += weights[rows, other][:, None] * offsets[rows, g]
        return out

    def refine(self, targets: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Targets (N, F, 3) refined from this frame alone (a frame held still)."""
        return self.apply(targets, weights, self.offsets(targets, weights))

    def step(
        self,
        mapped: np.ndarray,
        scores: np.ndarray,
        gaps: np.ndarray,
        weights: np.ndarray | None,
        offsets: np.ndarray | None,
        partner: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """One frame on from the previous `weights` (N, F - 1), `offsets` (N, F, 3) and thumb's `partner` (N,;
        from the weights when None) (all None: a held frame): this frame's targets (N, F, 3), weights, offsets
        and partner, from mapped targets, scores and human gaps."""
        new_weights = next_weights(weights, scores, gaps, self.config)
        if partner is None and weights is not None:
            partner = _partner(weights)
        new_partner = next_partner(partner, new_weights * self._has_templates, scores, self.config.partner_margin)
        now = self.offsets(mapped, new_weights, new_partner)
        new_offsets = next_offsets(offsets, weights, now, new_weights, self.config.smoothing, partner, new_partner)
        return self.apply(mapped, new_weights, new_offsets, new_partner), new_weights, new_offsets, new_partner


class PinchTracker:
    """Moves the solved joints of pinching pairs: toward their refined targets (`follow`), or, tracking the robot's
    pinch manifold, to a closed pinch at the mapped pair's contact point (`track`), by a few damped Gauss-Newton
    steps on the pairs' own joints.

    Per row, over the thumb's and every pulled finger's own joints (within the solver table's range), it
    minimises  sum_p [ w_p |t - f_p|^2 + lambda |(t + f_p)/2 - c_p|^2 + (1 - w_p) |f_p - m_p|^2 ]
    + (1 - max_p w_p) |t - m_t|^2,  with t, f_p the robot tips, m the mapped targets and c_p their midpoint:
    the gap term closes the pair, the contact term carries the pair's common motion (rolling, sliding; one
    finger moving moves c_p by half of it), and a small weight degrades to following the targets.
    """

    def __init__(self, solver: FingerSolver, hand: HandModel, config: ContactConfig):
        self.solver = solver
        self.hand = hand
        self.config = config
        self._kinematics: FingerKinematics | None = None

    @property
    def kinematics(self) -> FingerKinematics:
        """The numpy FK of the hand's fingers, built on first use (only tracking needs it)."""
        if self._kinematics is None:
            self._kinematics = FingerKinematics(self.hand)
        return self._kinematics

    def follow(self, q: np.ndarray, targets: np.ndarray, weights: np.ndarray) -> np.ndarray:
        """Joints (N, D) from solved joints q (N, D): `ik_steps` damped least-squares steps of the thumb's and each
        pulled finger's own joints toward its refined target (N, F, 3), each step scaled by the finger's pull
        weight (N, F - 1) (the thumb's: its most pulled pair's), so entering and leaving a pinch stay smooth."""
        out = np.array(q, dtype=np.float64, copy=True)
        weights = np.asarray(weights, dtype=np.float64)
        rows = np.flatnonzero((weights > 0).any(-1))
        if len(rows) == 0 or self.config.ik_steps == 0:
            return out
        scale = np.concatenate([weights[rows].max(-1, keepdims=True), weights[rows]], axis=-1)  # (n, F)
        fingers = np.flatnonzero(scale.any(0))
        q_rows, goal = out[rows], np.asarray(targets, dtype=np.float64)[rows]
        for _ in range(self.config.ik_steps):
            tips, jac = self.kinematics.tips_and_jacobians(q_rows, fingers)
            for c, f in enumerate(fingers):
                self.solver.own_step(q_rows, jac[:, c], tips[:, c] - goal[:, f], f, scale[:, f])
        out[rows] = q_rows
        return out

    def keep_open(self, q: np.ndarray, targets: np.ndarray, gaps: np.ndarray) -> np.ndarray:
        """Joints (N, D) from solved joints q (N, D) with each held-open pair kept open on the robot: where a
        finger's solved tip lies nearer the solved thumb's than the floor `hold_open` holds its target (N, F, 3) to
        (human gaps (N, F - 1)), `ik_steps` damped least-squares steps of the finger's own joints move it out along
        the pair to the floor (the table's samples can leave a held target a few millimetres inside it)."""
        config = self.config
        if config.hold_open_m == 0 or config.ik_steps == 0:
            return q
        between = targets[:, 1:] - targets[:, :1]
        square = np.einsum("...i,...i->...", between, between)
        near = (square < (_CHECK_FLOORS * config.hold_open_m) ** 2) & (gaps > config.open_gap_m)
        if not near.any():  # the hot path: no held pair's targets near the floor
            return q
        floor = config.hold_open_m * release(gaps, config)  # (N, P)
        near &= square < (_CHECK_FLOORS * floor) ** 2
        rows = np.flatnonzero(near.any(-1))
        if len(rows) == 0:
            return q
        out = np.array(q, dtype=np.float64, copy=True)
        pairs = np.flatnonzero(near[rows].any(0))
        fingers = np.concatenate([[0], pairs + 1])
        q_rows, floor, near = out[rows], floor[rows][:, pairs], near[rows][:, pairs]
        for _ in range(config.ik_steps):
            tips, jac = self.kinematics.tips_and_jacobians(q_rows, fingers)
            apart = tips[:, 1:] - tips[:, :1]  # (n, C - 1, 3)
            distance = np.maximum(np.linalg.norm(apart, axis=-1), 1e-9)
            short = np.where(near, np.maximum(floor - distance, 0.0), 0.0)
            for c, f in enumerate(fingers[1:]):
                if (short[:, c] > 0).any():
                    residual = -(short[:, c] / distance[:, c])[:, None] * apart[:, c]  # tip - goal
                    self.solver.own_step(q_rows, jac[:, c + 1], residual, f)
        out[rows] = q_rows
        return out

    def track(
        self, q: np.ndarray, mapped: np.ndarray, weights: np.ndarray, start: np.ndarray | None = None
    ) -> np.ndarray:
        """Joints (N, D) from solved joints q (N, D), targets (N, F, 3) and pull weights (N, F - 1); the
        pairs' joints start from `start` (N, D) where given (the previous solution), else from q."""
        out = np.array(q, dtype=np.float64, copy=True)
        weights = np.asarray(weights, dtype=np.float64)
        active = weights > self.config.track_from
        rows = np.flatnonzero(active.any(-1))
        if len(rows) == 0:
            return out
        codes = active[rows] @ (1 << np.arange(active.shape[-1]))  # rows pulling the same pairs share a system
        for code in np.unique(codes):
            mine = rows[codes == code]
            pulled = active[mine[0]]
            fingers = np.concatenate([[0], np.flatnonzero(pulled) + 1])
            cols = np.concatenate([self.solver.own[f] for f in fingers])
            if start is not None:
                out[np.ix_(mine, cols)] = np.asarray(start, dtype=np.float64)[np.ix_(mine, cols)]
            out[mine] = self._steps(out[mine], mapped[mine][:, fingers], weights[mine][:, pulled], fingers, cols)
        return out

    def _steps(self, q: np.ndarray, targets: np.ndarray, w: np.ndarray, fingers: np.ndarray, cols: np.ndarray):
        """Damped Gauss-Newton on q[:, cols] for thumb + pulled fingers (targets (n, C, 3), weights (n, C - 1))."""
        n = len(w)
        lam = self.config.contact_gain
        root_w, root_free = np.sqrt(w)[..., None], np.sqrt(1.0 - w)[..., None]  # (n, P, 1)
        root_thumb = np.sqrt(1.0 - w.max(-1))[:, None, None]  # (n, 1, 1)
        middle = (targets[:, :1] + targets[:, 1:]) / 2  # (n, P, 3)
        low, high = self.solver.q_low[cols], self.solver.q_high[cols]
        damping = 1e-5 * np.eye(len(cols))
        for _ in range(self.config.track_steps):
            tips, jac = self.kinematics.tips_and_jacobians(q, fingers)
            jac = jac[..., cols]  # (n, C, 3, J)
            thumb, finger = tips[:, :1], tips[:, 1:]
            residual = np.concatenate(
                [
                    root_w * (thumb - finger),
                    np.sqrt(lam) * ((thumb + finger) / 2 - middle),
                    root_free * (finger - targets[:, 1:]),
                    root_thumb * (thumb - targets[:, :1]),
                ],
                axis=1,
            ).reshape(n, -1)
            j_thumb, j_finger = jac[:, :1], jac[:, 1:]
            rw, rf = root_w[..., None], root_free[..., None]
            system = np.concatenate(
                [
                    rw * (j_thumb - j_finger),
                    np.sqrt(lam) * (j_thumb + j_finger) / 2,
                    rf * j_finger,
                    root_thumb[..., None] * j_thumb,
                ],
                axis=1,
            ).reshape(n, -1, len(cols))
            step = damped_step(system, residual, damping)
            # Joints at a limit that the step pushes further out are held there and the step solved again
            # (a clipped step stalls against the limit instead of closing the pair with the other joints).
            blocked = ((q[:, cols] <= low) & (step > 0)) | ((q[:, cols] >= high) & (step < 0))
            if blocked.any():
                step = damped_step(system * ~blocked[:, None, :], residual, damping)
            q[:, cols] = np.clip(q[:, cols] - step, low, high)
        return q


class ContactState:
    """The stateful runtime's contact refinement: the pull weights, the contact offsets and the thumb's partner,
    carried from frame to frame (`next_weights`, `next_offsets`, `next_partner`), none before the first pinch."""

    def __init__(self, n_fingers: int, config: ContactConfig):
        self.config = config
        self.weights = np.zeros(n_fingers - 1)
        self.offsets = np.zeros((n_fingers, 3))
        self.partner = np.array(-1)
        self.active = False

    def reset(self) -> None:
        self.weights[:] = 0.0
        self.offsets[:] = 0.0
        self.partner = np.array(-1)
        self.active = False

    def step(
        self, scores: np.ndarray, gaps: np.ndarray, mapped: np.ndarray, refinement: ContactRefinement
    ) -> np.ndarray:
        """This frame's targets (F, 3) from its scores and human gaps (P,) and mapped targets (F, 3)."""
        targets, weights, offsets, partner = refinement.step(
            mapped[None], scores, gaps, self.weights[None], self.offsets[None], self.partner[None]
        )
        self.weights, self.offsets, self.partner = weights[0], offsets[0], partner[0]
        self.active = bool(self.weights.any())
        return targets[0]
