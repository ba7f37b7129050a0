"""The runtime `Retargeter`: human fingertips -> robot joints, f_m then f_c then f_s, fast and stateful.

Per frame (`retarget`): map the human tips with the per-finger MLPs and score the thumb-finger pairs with
the contact classifier in one numpy pass (`numpy_mlp.FrameNet`), pull the targets of pinching pairs onto a
closed robot pinch around the mapped pair's midpoint (`contact.ContactRefinement`, graded by the score; its
weight and contact offsets smoothed from frame to frame, so each frame's motion passes on), hold apart a pair the
glove reads open (`contact.hold_open`), then search each finger's table (one stacked kd-tree query over the
human-like samples and those beyond their reach; continuity from the last configuration when the solver is
configured for it), step the pulled fingers' joints onto their refined targets (`contact.PinchTracker.follow`)
and a held-open finger solved inside its floor back out to it (`contact.PinchTracker.keep_open`).
`step_batch` is the same step over N frames, each from its own previous state (`BatchState`), the protocol
the motion metrics score; `retarget_batch` takes every frame as held still.
`contact_mode = "track"` replaces that step: a few damped Gauss-Newton steps on the pulled pairs' joints close
each pair about its refined contact point (`contact.PinchTracker.track`).
`contact_mode = "snap"` is the paper's inference instead: the solved joints of a pair scoring > 0.5 replaced
by its nearest pinch templates' (it closes pinches but freezes the pair).

Another operator's hand is scaled about the wrist to the training hand's size first (`set_operator`, with
the palm length the glove measures; `human.hand_size`): the mapper reads positions only.

Garbage in never becomes a command: a wrong shape, NaN or inf raises `AnyDexRTError`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

import lerobot_anydexrt
from lerobot_anydexrt.errors import AnyDexRTError, ArtifactError
from lerobot_anydexrt.frames import FINGERS
from lerobot_anydexrt.hands import builtin_hands, load_hand
from lerobot_anydexrt.hands.tables import sample_table, table_key
from lerobot_anydexrt.human.hand_size import PLAUSIBLE_PALM_M, is_plausible_palm
from lerobot_anydexrt.retarget import artifact, numpy_mlp
from lerobot_anydexrt.retarget.contact import (
    ContactConfig,
    ContactRefinement,
    ContactState,
    PinchTracker,
    hold_open,
    human_gaps,
)
from lerobot_anydexrt.retarget.normalization import Normalizer
from lerobot_anydexrt.retarget.pinch_templates import PinchTemplates
from lerobot_anydexrt.retarget.solver import FingerSolver, SolverConfig

if TYPE_CHECKING:
    from lerobot_anydexrt.hands.model import HandModel

CONTACT_THRESHOLD = 0.5  # the snap's score threshold
CONTACT_MODES = ("track", "refine", "snap")
# Fingertips farther than this from the wrist are not metres of a human hand (the mapper would overflow).
MAX_INPUT_M = 10.0
_FAR_INPUT = f"Human fingertips lie more than {MAX_INPUT_M:.0f} m from the wrist; give them in metres, wrist frame."


@dataclass(frozen=True)
class TableRef:
    """Which cached sample table the solver searches (rebuilt from the hand on load, never stored)."""

    sampler: str = "human_like"
    n: int = 100_000
    seed: int = 0


@dataclass(frozen=True)
class BatchState:
    """What a batch of frames leaves for the next frame of each row: joints (N, D) and, where the contact
    refinement ran, pull weights (N, F - 1), contact offsets (N, F, 3) and the thumb's partner (N,) (None: a held
    frame's own; the partner: the most pulled pair)."""

    q: np.ndarray
    weights: np.ndarray | None = None
    offsets: np.ndarray | None = None
    partner: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.q)

    def take(self, rows: np.ndarray) -> BatchState:
        """The state of `rows` (a metric repeating samples to match its perturbed inputs)."""
        return BatchState(*(None if a is None else a[rows] for a in (self.q, self.weights, self.offsets, self.partner)))


def _hand_reference(hand: HandModel) -> str:
    """What `load_hand` needs to find this hand again: its built-in name, or its spec file."""
    source = hand.spec.source
    return hand.name if hand.name in builtin_hands() or source is None else str(source)


def _check_frame(x: Any) -> np.ndarray:
    """One frame (5, 3), checked with the fewest calls (the hot path): NaN and inf survive a sum, and a
    Python sum of 15 floats costs half of numpy's."""
    array = np.asarray(x, dtype=np.float64)
    if array.shape != (len(FINGERS), 3):
        raise AnyDexRTError(f"Human fingertips must have shape (5, 3) (thumb..pinky, metres), got {array.shape}.")
    values = array.ravel().tolist()
    if not math.isfinite(sum(values)):
        raise AnyDexRTError("Human fingertips contain NaN or infinite values; no command is produced from them.")
    if max(values) > MAX_INPUT_M or min(values) < -MAX_INPUT_M:
        raise AnyDexRTError(_FAR_INPUT)
    return array


def _check_fingertips(x: Any, lead: str) -> np.ndarray:
    array = np.asarray(x, dtype=np.float64)
    if array.shape[-2:] != (len(FINGERS), 3) or (lead == "batch" and array.ndim != 3):
        want = "(N, 5, 3)" if lead == "batch" else "(..., 5, 3)"
        raise AnyDexRTError(f"Human fingertips must have shape {want} (thumb..pinky, metres), got {array.shape}.")
    if not np.isfinite(array).all():
        raise AnyDexRTError("Human fingertips contain NaN or infinite values; no command is produced from them.")
    if array.size and np.abs(array).max() > MAX_INPUT_M:
        raise AnyDexRTError(_FAR_INPUT)
    return array


class Retargeter:
    """A trained AnyDexRT retargeter for one hand. Build with `load(dir)` or `from_trained(trained, hand)`."""

    def __init__(
        self,
        hand: HandModel,
        tensors: dict[str, np.ndarray],
        human_norm: Normalizer,
        robot_norm: Normalizer,
        solver: FingerSolver,
        templates: PinchTemplates,
        table: TableRef,
        info: dict[str, Any],
        palm_length_m: float | None = None,
        contact_config: ContactConfig | None = None,
    ):
        self.hand = hand
        self.tensors = tensors
        self.human_norm = human_norm
        self.robot_norm = robot_norm
        self.solver = solver
        self.templates = templates
        self.table = table
        self.info = info
        self.mapper = numpy_mlp.layers_from_state(tensors, "mapper.net.")
        self.classifier = numpy_mlp.layers_from_state(tensors, "classifier.net.")
        # Contact refinement on/off (the classifier ablation); impossible without a classifier.
        self.use_contact = bool(self.classifier)
        self.contact_mode = "refine"
        self.n_fingers = len(hand.fingers)
        self._template_axes = templates.axes(hand, solver.neutral)  # the refinement's look-up keys (one FK call)
        self.use_contact_config(contact_config or ContactConfig())
        if not self.mapper or self.mapper[0][0].shape[0] != self.n_fingers:
            raise ArtifactError(
                f"The retargeter's weights do not fit hand {hand.name!r} with {self.n_fingers} fingers; re-train it."
            )
        self._r_center, self._r_scale = robot_norm.center, robot_norm.scale[:, None]
        self._last: np.ndarray | None = None
        self.palm_length_m = palm_length_m  # the training operator's (None: unknown, no size match)
        self.operator_scale = 1.0
        self._use_human_normaliser(human_norm)

    def _use_human_normaliser(self, norm: Normalizer) -> None:
        self._h_center, self._h_scale = norm.center, norm.scale[:, None]
        # Single-frame path: mapper and classifier in one float32 stack, normalisation folded in.
        self._frame_net = numpy_mlp.FrameNet(self.mapper, self.classifier, norm, self.robot_norm)

    def set_operator(self, palm_length_m: float | None) -> float:
        """Scale the next operator's hand to the training hand's size; returns the factor applied.

        `palm_length_m`: the operator's wrist to middle-knuckle distance (`hand_size.operator_palm_length`
        of their glove keypoints); None, or an artifact that does not know its training hand's size,
        means no scaling. Costs nothing per frame: the factor is folded into the first layer.
        """
        factor = 1.0
        if palm_length_m is not None and self.palm_length_m is not None:
            if not is_plausible_palm(palm_length_m):
                lo, hi = PLAUSIBLE_PALM_M
                raise AnyDexRTError(
                    f"The operator's palm length must be {1000 * lo:.0f}-{1000 * hi:.0f} mm in metres, got "
                    f"{palm_length_m!r}."
                )
            factor = self.palm_length_m / float(palm_length_m)
        self.operator_scale = factor
        self._use_human_normaliser(self.human_norm.for_inputs_scaled_by(factor))
        return factor

    # --- construction -----------------------------------------------------------------------------
    @staticmethod
    def _solver(hand: HandModel, table: TableRef, config: SolverConfig) -> FingerSolver:
        samples = sample_table(hand, sampler=table.sampler, n=table.n, seed=table.seed)
        reach = None if config.reach_sampler is None else sample_table(hand, config.reach_sampler, table.n, table.seed)
        return FingerSolver(hand, samples.q, samples.tips, config, samples.frames, reach)

    def use_contact_config(self, config: ContactConfig) -> None:
        """Refine contacts with other settings (the same templates); resets the state."""
        self.refinement = ContactRefinement(self.templates, self.solver, config, self._template_axes)
        self.tracker = PinchTracker(self.solver, self.hand, config)
        self._contact_state = ContactState(self.n_fingers, config)
        # Below this logit no pair is pulled (the hot path skips the refinement).
        self._pull_logit = math.log(config.low / (1.0 - config.low)) if config.low > 0 else -math.inf
        self._touch_m = config.touch_fade_m  # nor below this human gap (the touch rule)
        self._last = None

    def use_solver(self, config: SolverConfig) -> None:
        """Solve with other settings (blend, continuity, IK) over the same sample table; resets the state.

        The pinch templates stay: they are built from the table, not from the settings."""
        self.solver = self._solver(self.hand, self.table, config)
        self.use_contact_config(self.refinement.config)

    @classmethod
    def _assemble(
        cls, hand, tensors, human_norm, robot_norm, solver_config, table, templates, info, palm_length_m, contact=None
    ) -> Retargeter:
        solver = cls._solver(hand, table, solver_config)
        if templates is None:
            templates = PinchTemplates.build(solver)
        info = {**info, "table_key": table_key(hand, table.sampler, table.n, table.seed)}
        return cls(hand, tensors, human_norm, robot_norm, solver, templates, table, info, palm_length_m, contact)

    @classmethod
    def from_trained(
        cls,
        trained: Any,
        hand: HandModel,
        table: TableRef | None = None,
        solver_config: SolverConfig | None = None,
        templates: PinchTemplates | None = None,
    ) -> Retargeter:
        """Runtime from a `training.TrainedRetargeter` (mapper, classifier, normalisers, history, config).

        `templates`: pinch templates already built for this hand and table (they depend on nothing the
        training learns), to skip their ~20 s build when training one hand repeatedly.
        """
        if trained.hand_name != hand.name or tuple(trained.fingers) != tuple(hand.fingers):
            raise AnyDexRTError(f"This training result is for hand {trained.hand_name!r}, not {hand.name!r}.")
        nets = {"mapper": trained.mapper} | ({"classifier": trained.contact} if trained.contact is not None else {})
        tensors = {
            f"{name}.{k}": v.detach().cpu().double().numpy()
            for name, net in nets.items()
            for k, v in net.state_dict().items()
        }
        info = {
            "training": {
                "config": trained.config.to_dict(),
                "seed": trained.config.seed,
                "losses_per_epoch": trained.history,
                "train_seconds": trained.train_seconds,
            }
        }
        table = table or TableRef(sampler=trained.config.constants.robot_sampler, n=trained.config.robot_table_size)
        config = solver_config or SolverConfig()
        return cls._assemble(
            hand, tensors, trained.human_norm, trained.robot_norm, config, table, templates, info, trained.palm_length_m
        )

    @classmethod
    def load(cls, directory: str | Path, hand: HandModel | None = None) -> Retargeter:
        """Load an artifact directory; `hand` overrides the hand the manifest names (e.g. a moved spec file)."""
        tensors, manifest = artifact.load_artifact(directory)
        hand = hand or load_hand(manifest["hand"]["spec"])
        artifact.check_side(manifest, hand.spec.side, directory)
        artifact.check_hand(manifest, hand.name, hand.urdf_hash, directory)
        try:
            human_norm = Normalizer.from_dict(manifest["normalization"]["human"])
            robot_norm = Normalizer.from_dict(manifest["normalization"]["robot"])
            solver = manifest["solver"]
            table = TableRef(**solver["table"])
            config = SolverConfig.from_dict(solver["config"])
            contact = ContactConfig.from_dict(manifest["contact"]) if "contact" in manifest else None
            palm = manifest.get("human", {}).get("palm_length_m")
            if palm is not None and not (isinstance(palm, (int, float)) and is_plausible_palm(palm)):
                raise TypeError(f"human.palm_length_m is {palm!r}")
        except (AnyDexRTError, KeyError, TypeError) as exc:
            raise ArtifactError(f"The manifest of {directory} is malformed ({exc}); re-run `anydexrt train`.") from None
        pinch_keys = [f"pinch.{f}.{part}" for f in range(1, len(hand.fingers)) for part in ("joints", "q", "tips")]
        artifact.require(tensors, ["mapper.net.w0", *pinch_keys], directory)
        artifact.check_values(tensors, hand.lower, hand.upper, directory)
        templates = PinchTemplates.from_tensors(tensors, len(hand.fingers))
        weights = {k: v for k, v in tensors.items() if not k.startswith("pinch.")}
        info = {k: manifest[k] for k in ("training", "versions") if k in manifest}
        out = cls._assemble(hand, weights, human_norm, robot_norm, config, table, templates, info, palm, contact)
        if out.info["table_key"] != solver["table_key"]:
            raise ArtifactError(
                f"The solver table of {directory} ({table.sampler}, n={table.n}, seed={table.seed}) no longer matches "
                "what this package samples for the hand; re-train the retargeter."
            )
        return out

    def save(self, directory: str | Path) -> Path:
        """Write the artifact directory (weights.safetensors + manifest.json)."""
        import torch

        manifest = {
            "hand": {
                "name": self.hand.name,
                "side": self.hand.spec.side,
                "spec": _hand_reference(self.hand),
                "urdf_hash": self.hand.urdf_hash,
                "fingers": list(self.hand.fingers),
                "joint_names": self.joint_names,
            },
            "normalization": {"human": self.human_norm.to_dict(), "robot": self.robot_norm.to_dict()},
            "human": {"palm_length_m": self.palm_length_m},
            "solver": {
                "table": asdict(self.table),
                "table_key": self.info["table_key"],
                "config": self.solver.config.to_dict(),
                "pinch_templates": self.templates.counts(),
            },
            "contact": self.refinement.config.to_dict(),
            "versions": {
                "lerobot_anydexrt": lerobot_anydexrt.__version__,
                "torch": torch.__version__,
                "numpy": np.__version__,
            },
            **{k: v for k, v in self.info.items() if k == "training"},
        }
        return artifact.save_artifact(directory, {**self.tensors, **self.templates.to_tensors()}, manifest)

    # --- the pipeline -----------------------------------------------------------------------------
    @property
    def joint_names(self) -> list[str]:
        return list(self.hand.joint_names)

    def reset(self) -> None:
        """Forget the last configuration (the next frame is solved without continuity)."""
        self._last = None
        self._contact_state.reset()

    def _map(self, x: np.ndarray) -> np.ndarray:
        """Checked human tips (B, 5, 3) -> mapped robot tips (B, F, 3)."""
        z = (x[:, : self.n_fingers] - self._h_center) / self._h_scale
        y = numpy_mlp.forward(self.mapper, z.transpose(1, 0, 2)).transpose(1, 0, 2)
        return y * self._r_scale + self._r_center

    def _contact(self, x: np.ndarray) -> np.ndarray:
        """Checked human tips (B, 5, 3) -> pinch probability per thumb-finger pair (B, F - 1)."""
        z = (x[:, : self.n_fingers] - self._h_center) / self._h_scale
        pairs = np.concatenate([np.broadcast_to(z[:, :1], z[:, 1:].shape), z[:, 1:]], axis=-1)  # (B, P, 6)
        logits = numpy_mlp.forward(self.classifier, pairs.transpose(1, 0, 2))[..., 0].T
        return 1.0 / (1.0 + np.exp(-logits))

    def map_fingertips(self, x: Any) -> np.ndarray:
        """f_m only: human tips (..., 5, 3) -> mapped robot fingertip targets (..., F, 3)."""
        array = _check_fingertips(x, "any")
        flat = array.reshape(-1, len(FINGERS), 3)
        return self._map(flat).reshape(*array.shape[:-2], self.n_fingers, 3)

    def contact(self, x: Any) -> np.ndarray:
        """f_c only: human tips (..., 5, 3) -> pinch probability of each thumb-finger pair (..., F - 1)."""
        if not self.classifier:
            raise AnyDexRTError("This retargeter was trained without contact data, so it has no contact classifier.")
        array = _check_fingertips(x, "any")
        flat = array.reshape(-1, len(FINGERS), 3)
        return self._contact(flat).reshape(*array.shape[:-2], self.n_fingers - 1)

    def retarget(self, fingertips: Any) -> np.ndarray:
        """One frame: human tips (5, 3) -> joints (D,), continuing from the last frame's configuration.

        The hot path (`docs/bench-latency.md`): one `FrameNet` call, the contact refinement only while some
        pair's score is above the refinement's `low`, its gap within the touch rule's or its pull has not decayed yet,
        one stacked kd-tree query.
        """
        frame = _check_frame(fingertips)
        out = self._frame_net(frame)
        mapped = out[: self.n_fingers]
        logits = out[self.n_fingers :, 0].tolist() if self.use_contact else None  # a list: max() costs < 1 us
        state = self._contact_state
        refined = bool(logits) and self.contact_mode != "snap"
        pulled = was_pulled = False
        if refined:
            gaps = human_gaps(frame, self.n_fingers, self.operator_scale)
            pulled = max(logits) > self._pull_logit or state.active or gaps.min() < self._touch_m
            if pulled:
                was_pulled = state.active
                scores = 1.0 / (1.0 + np.exp(-np.array(logits)))
                mapped = state.step(scores, gaps, mapped, self.refinement)
            mapped = hold_open(mapped, gaps, self.refinement.config)
        q = self.solver.solve_one(mapped, self._last)
        if pulled and state.weights.any() and self.contact_mode == "track":
            warm = was_pulled and self._last is not None  # continuity: the solver may switch branch in a pinch
            q = self.tracker.track(q[None], mapped[None], state.weights[None], self._last[None] if warm else None)[0]
        elif pulled and state.weights.any():
            q = self.tracker.follow(q[None], mapped[None], state.weights[None])[0]
        if refined:
            q = self.tracker.keep_open(q[None], mapped[None], gaps[None])[0]
        if logits and self.contact_mode == "snap" and max(logits) > 0.0:
            scores = 1.0 / (1.0 + np.exp(-np.array(logits)))
            q = self.templates.snap_one(q, mapped, scores, self.solver, CONTACT_THRESHOLD)
        q = np.clip(q, self.hand.lower, self.hand.upper)  # whatever the artifact holds, never beyond the limits
        self._last = q
        return q.copy()

    def step_batch(self, x: Any, state: BatchState | None = None) -> tuple[np.ndarray, BatchState]:
        """N frames (N, 5, 3), row i one frame on from row i of `state` (the runtime's step, batched):
        joints (N, D) and the state they leave. Without a state each frame is taken as held still."""
        array = _check_fingertips(x, "batch")
        mapped = self._map(array)
        weights = offsets = partner = None
        if self.use_contact and self.contact_mode != "snap":  # "refine" and "track" both pull the targets
            gaps = human_gaps(array, self.n_fingers, self.operator_scale)
            previous = (None, None, None) if state is None else (state.weights, state.offsets, state.partner)
            mapped, weights, offsets, partner = self.refinement.step(mapped, self._contact(array), gaps, *previous)
            mapped = hold_open(mapped, gaps, self.refinement.config)
        q_init = None if state is None else state.q
        q = self.solver.solve(mapped, q_init)
        if weights is not None and self.contact_mode == "track":
            q = self.tracker.track(q, mapped, weights, q_init if self.tracker.config.warm_start else None)
        elif weights is not None:
            q = self.tracker.follow(q, mapped, weights)
        if weights is not None:
            q = self.tracker.keep_open(q, mapped, gaps)
        if self.use_contact and self.contact_mode == "snap":
            q = self.templates.snap(q, mapped, self._contact(array), self.solver, CONTACT_THRESHOLD)
        q = np.clip(q, self.hand.lower, self.hand.upper)
        return q, BatchState(q, weights, offsets, partner)

    def retarget_batch(self, x: Any, q_init: np.ndarray | None = None) -> np.ndarray:
        """N frames (N, 5, 3), each held still -> joints (N, D); row i continues from q_init[i] when given."""
        return self.step_batch(x, None if q_init is None else BatchState(np.asarray(q_init, dtype=np.float64)))[0]

    __call__ = retarget_batch
