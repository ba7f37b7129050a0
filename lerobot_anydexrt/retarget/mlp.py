"""The paper's networks: F independent per-finger MLPs evaluated in one batched call.

The mapper f_m has one (3, 128, 128, 3) sub-net per finger and the contact classifier f_c one
(6, 128, 128, 1) + sigmoid sub-net per thumb-finger pair (appendix B). Looping over five tiny
`nn.Linear` stacks costs five times the Python and kernel-launch overhead at batch 1 (the runtime) and
at batch 2048 (training), so the weights of all sub-nets are stacked and each layer is one
`torch.baddbmm` over the sub-net dimension. The sub-nets stay mathematically independent.

State-dict names are fixed (`net.w0`, `net.b0`, ... with shapes (S, in, out) and (S, 1, out)) because
the artifact stores them in safetensors.
"""

from __future__ import annotations

import math

import torch
from torch import nn

MAPPER_SIZES: tuple[int, ...] = (3, 128, 128, 3)
CONTACT_SIZES: tuple[int, ...] = (6, 128, 128, 1)


class BatchedMLP(nn.Module):
    """S independent MLPs with ReLU between layers: (S, B, sizes[0]) -> (S, B, sizes[-1])."""

    def __init__(self, n_nets: int, sizes: tuple[int, ...], generator: torch.Generator | None = None) -> None:
        super().__init__()
        if n_nets < 1 or len(sizes) < 2:
            raise ValueError(f"need at least one sub-net and two layer sizes, got {n_nets} and {sizes}")
        self.n_nets = n_nets
        self.sizes = tuple(sizes)
        for layer, (n_in, n_out) in enumerate(zip(sizes[:-1], sizes[1:])):
            # nn.Linear's default initialisation, drawn per sub-net: U(-1/sqrt(in), 1/sqrt(in)).
            bound = 1.0 / math.sqrt(n_in)
            w = (torch.rand(n_nets, n_in, n_out, generator=generator) * 2.0 - 1.0) * bound
            b = (torch.rand(n_nets, 1, n_out, generator=generator) * 2.0 - 1.0) * bound
            self.register_parameter(f"w{layer}", nn.Parameter(w))
            self.register_parameter(f"b{layer}", nn.Parameter(b))

    @property
    def n_layers(self) -> int:
        return len(self.sizes) - 1

    def layer(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        """Weights (S, in, out) and bias (S, 1, out) of layer i."""
        return getattr(self, f"w{i}"), getattr(self, f"b{i}")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.dim() != 3 or x.shape[0] != self.n_nets or x.shape[-1] != self.sizes[0]:
            raise ValueError(f"expected input (S={self.n_nets}, B, {self.sizes[0]}), got {tuple(x.shape)}")
        h = x
        for i in range(self.n_layers):
            w, b = self.layer(i)
            h = torch.baddbmm(b, h, w)
            if i < self.n_layers - 1:
                h = torch.relu(h)
        return h


class FingertipMapper(nn.Module):
    """f_m: normalised human fingertips (B, F, 3) -> normalised robot fingertips (B, F, 3), finger by finger."""

    def __init__(self, n_fingers: int, generator: torch.Generator | None = None) -> None:
        super().__init__()
        self.n_fingers = n_fingers
        self.net = BatchedMLP(n_fingers, MAPPER_SIZES, generator)

    def forward_fingers(self, x: torch.Tensor) -> torch.Tensor:
        """Finger-major form used by training: (F, B, 3) -> (F, B, 3), no transposes."""
        return self.net(x)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-2:] != (self.n_fingers, 3):
            raise ValueError(f"expected fingertips (..., {self.n_fingers}, 3), got {tuple(x.shape)}")
        lead = x.shape[:-2]
        flat = x.reshape(-1, self.n_fingers, 3).transpose(0, 1)
        return self.net(flat).transpose(0, 1).reshape(*lead, self.n_fingers, 3)


class ContactClassifier(nn.Module):
    """f_c: normalised human fingertips (B, >= n_pairs + 1, 3) -> pinch probability per thumb-finger pair (B, n_pairs).

    Sub-net i sees (thumb, finger i + 1) concatenated; extra human fingers (the pinky for a 4-finger
    robot) are ignored.
    """

    def __init__(self, n_pairs: int, generator: torch.Generator | None = None) -> None:
        super().__init__()
        self.n_pairs = n_pairs
        self.net = BatchedMLP(n_pairs, CONTACT_SIZES, generator)

    def pair_inputs(self, x: torch.Tensor) -> torch.Tensor:
        """(..., >= n_pairs + 1, 3) -> (n_pairs, N, 6) with N the flattened leading dimensions."""
        if x.dim() < 2 or x.shape[-1] != 3 or x.shape[-2] < self.n_pairs + 1:
            raise ValueError(f"expected fingertips (..., >= {self.n_pairs + 1}, 3), got {tuple(x.shape)}")
        flat = x.reshape(-1, x.shape[-2], 3)
        thumb = flat[:, :1].expand(-1, self.n_pairs, -1)
        pairs = torch.cat([thumb, flat[:, 1 : self.n_pairs + 1]], dim=-1)  # (N, P, 6)
        return pairs.transpose(0, 1)

    def logits(self, x: torch.Tensor) -> torch.Tensor:
        """Pre-sigmoid scores (..., n_pairs); training uses these with a stable BCE."""
        out = self.net(self.pair_inputs(x))[..., 0].transpose(0, 1)
        return out.reshape(*x.shape[:-2], self.n_pairs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.sigmoid(self.logits(x))
