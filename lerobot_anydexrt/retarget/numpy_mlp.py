"""The stacked per-finger MLPs of `retarget.mlp` evaluated in numpy, for the runtime.

Why numpy: at batch 1 a torch call costs ~10 us of dispatch per operation, which alone would spend the
100 us per-frame budget; the same arithmetic on the weights copied out of torch takes a few
microseconds. Layers are (S, in, out) weights and (S, 1, out) biases with ReLU between them, exactly the
`BatchedMLP` layout, so `forward` matches torch to float rounding (the batched path and the metrics).

`FrameNet` is the single-frame hot path: mapper and classifier in one stack, float32, both normalisers
folded into the first and last layers, preallocated buffers. At batch 1 the cost is reading the weights:
the nine hidden 128 x 128 layers of a five-finger hand are 1.2 MB in float64, more than a core's L2
cache, so float32 (0.6 MB) halves the time; its rounding (~1e-7 relative, sub-micrometre on a fingertip
target) is far below the solver table's spacing.
"""

from __future__ import annotations

import numpy as np

from lerobot_anydexrt.errors import ArtifactError
from lerobot_anydexrt.retarget.normalization import Normalizer

Layers = list[tuple[np.ndarray, np.ndarray]]
# Index of the constant 0 after the 15 raw coordinates of a frame (5 human fingers x 3).
_ZERO_SLOT = 15


def layers_from_state(state: dict[str, np.ndarray], prefix: str) -> Layers:
    """`[(w0, b0), (w1, b1), ...]` from a state dict with keys `{prefix}w{i}` / `{prefix}b{i}`."""
    layers: Layers = []
    while f"{prefix}w{len(layers)}" in state:
        i = len(layers)
        layers.append(
            (np.asarray(state[f"{prefix}w{i}"], dtype=np.float64), np.asarray(state[f"{prefix}b{i}"], dtype=np.float64))
        )
    return layers


def forward(layers: Layers, x: np.ndarray) -> np.ndarray:
    """(S, B, in) -> (S, B, out), ReLU between layers."""
    h = x
    last = len(layers) - 1
    for i, (w, b) in enumerate(layers):
        h = h @ w + b
        if i < last:
            np.maximum(h, 0.0, out=h)
    return h


def _fold_input(w: np.ndarray, b: np.ndarray, center: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First layer (S, 3k, H) taking metres: (x - c) / s @ w + b == x @ (w / s) + (b - (c / s) @ w).

    center (S, 3k) and scale (S, 3k) are each input's normaliser statistics, laid out like the inputs.
    """
    w_m = w / scale[:, :, None]
    return w_m, b - np.einsum("si,sih->sh", center, w_m)[:, None]


class FrameNet:
    """One frame through the mapper's F nets and the classifier's P nets together.

    `__call__(x (5, 3) metres) -> (S, 3)` float32: rows :F are the mapped robot fingertips in metres,
    rows F: hold each thumb-finger pair's logit in column 0 (pinch iff logit > 0). The returned array is
    an internal buffer, overwritten by the next call.
    """

    def __init__(self, mapper: Layers, classifier: Layers, human: Normalizer, robot: Normalizer):
        n_f, n_p = mapper[0][0].shape[0], (classifier[0][0].shape[0] if classifier else 0)
        if classifier and len(classifier) != len(mapper):
            raise ArtifactError(
                "The classifier and the mapper of this artifact have different depths; it is damaged, re-train it."
            )
        self.n_fingers, self.n_pairs = n_f, n_p
        c, s = human.center[:n_f], np.repeat(human.scale[:n_f, None], 3, axis=1)
        pair = np.arange(1, n_p + 1)
        # Gather of each net's six inputs from [x.ravel(), 0]: mapper f sees x_f (then zeros), pair p (x_0, x_{p+1}).
        finger_cols = np.arange(3 * n_f).reshape(n_f, 3)
        pad = np.full((n_f, 3), _ZERO_SLOT)
        self._index = np.concatenate(
            [
                np.concatenate([finger_cols, pad], axis=1),
                np.concatenate([np.tile(finger_cols[0], (n_p, 1)), finger_cols[pair]], axis=1),
            ]
        ).reshape(n_f + n_p, 1, 6)
        self._x = np.zeros(_ZERO_SLOT + 1, dtype=np.float32)

        w0, b0 = _fold_input(mapper[0][0], mapper[0][1], c, s)
        w0 = np.concatenate([w0, np.zeros_like(w0)], axis=1)  # (F, 6, H): the padded inputs weigh nothing
        first = [(w0, b0)]
        if n_p:
            first.append(
                _fold_input(
                    classifier[0][0],
                    classifier[0][1],
                    np.concatenate([np.tile(c[0], (n_p, 1)), c[pair]], axis=1),
                    np.concatenate([np.tile(s[0], (n_p, 1)), s[pair]], axis=1),
                )
            )
        (wm, bm), (rc, rs) = mapper[-1], (robot.center[:n_f], robot.scale[:n_f, None, None])
        last = [(wm * rs, bm * rs + rc[:, None])]
        if n_p:
            wc, bc = classifier[-1]
            last.append(
                (
                    np.pad(wc, ((0, 0), (0, 0), (0, 3 - wc.shape[-1]))),
                    np.pad(bc, ((0, 0), (0, 0), (0, 3 - bc.shape[-1]))),
                )
            )
        hidden = [[mapper[i]] + ([classifier[i]] if n_p else []) for i in range(1, len(mapper) - 1)]
        stacks = [first, *hidden, last]
        self._layers = [
            (
                np.ascontiguousarray(np.concatenate([w for w, _ in st]), dtype=np.float32),
                np.ascontiguousarray(np.concatenate([b for _, b in st]), dtype=np.float32),
            )
            for st in stacks
        ]
        self._buffers = [np.empty((n_f + n_p, 1, w.shape[-1]), dtype=np.float32) for w, _ in self._layers]
        self._zeros = [np.zeros_like(b) for b in self._buffers]  # ReLU against an array: a scalar 0 costs 2.5x

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self._x[:_ZERO_SLOT] = x.reshape(_ZERO_SLOT)
        h = self._x[self._index]
        last = len(self._layers) - 1
        for i, ((w, b), out, zeros) in enumerate(zip(self._layers, self._buffers, self._zeros)):
            np.matmul(h, w, out=out)
            np.add(out, b, out=out)
            if i < last:
                np.maximum(out, zeros, out=out)
            h = out
        return h[:, 0]
