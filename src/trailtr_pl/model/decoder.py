"""MapTRv2 map decoder: decoupled self-attention, deformable cross-attention, iterative point refinement.

Every query is one *point* of one *instance* (a centerline): tensors are (B, Q, m, d) for Q instances of
m points. Self-attention is decoupled as in MapTRv2: first across instances (the k-th points of all
instances talk to each other), then within an instance (its m points talk), which costs
O(m Q^2 + Q m^2) instead of O((Q m)^2).
"""

from __future__ import annotations

import torch
from torch import Tensor, nn

from trailtr_pl.model.attention import MultiScaleDeformableAttention


def inverse_sigmoid(x: Tensor, eps: float = 1e-5) -> Tensor:
    x = x.clamp(0.0, 1.0)
    return torch.log(x.clamp(min=eps) / (1.0 - x).clamp(min=eps))


class MLP(nn.Module):
    """``num_layers`` Linear layers with ReLU in between."""

    def __init__(self, in_dim: int, hidden_dim: int, out_dim: int, num_layers: int) -> None:
        super().__init__()
        dims = [in_dim] + [hidden_dim] * (num_layers - 1) + [out_dim]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims[:-1], dims[1:], strict=True))

    def forward(self, x: Tensor) -> Tensor:
        for i, layer in enumerate(self.layers):
            x = layer(x) if i == len(self.layers) - 1 else layer(x).relu()
        return x


class DecoderLayer(nn.Module):
    """Post-norm layer: inter-instance attn, intra-instance attn, deformable cross-attn, FFN."""

    def __init__(
        self,
        *,
        d_model: int = 256,
        num_heads: int = 8,
        dim_feedforward: int = 512,
        dropout: float = 0.1,
        num_levels: int = 3,
        num_sampling_points: int = 4,
    ) -> None:
        super().__init__()
        self.inter_attn = nn.MultiheadAttention(d_model, num_heads, dropout=dropout, batch_first=True)
        self.intra_attn = nn.MultiheadAttention(d_model, num_heads, dropout=dropout, batch_first=True)
        self.cross_attn = MultiScaleDeformableAttention(
            d_model=d_model, num_heads=num_heads, num_levels=num_levels, num_sampling_points=num_sampling_points
        )
        self.ffn = nn.Sequential(
            nn.Linear(d_model, dim_feedforward),
            nn.ReLU(),
            nn.Dropout(dropout),
            nn.Linear(dim_feedforward, d_model),
        )
        self.norms = nn.ModuleList(nn.LayerNorm(d_model) for _ in range(4))
        self.dropouts = nn.ModuleList(nn.Dropout(dropout) for _ in range(4))

    def forward(
        self,
        x: Tensor,
        pos: Tensor,
        reference: Tensor,
        features: list[Tensor],
        inter_mask: Tensor | None = None,
        frames: Tensor | None = None,
    ) -> Tensor:
        """
        Args:
            x: content (B, Q, m, d); pos: query position embedding, same shape.
            reference: (B, Q, m, 2) normalised (u, v) reference point of every point query.
            features: per level (B, d, H_l, W_l).
            inter_mask: (Q, Q) bool, True = instance i may NOT attend to instance j.
            frames: (L, 2, 2) where each level lies on the input (``attention.sampling_frames``).
        Returns:
            (B, Q, m, d)
        """
        B, Q, m, d = x.shape
        # Inter-instance: sequence over Q, one batch entry per (tile, point index).
        xt, pt = x.transpose(1, 2).reshape(B * m, Q, d), pos.transpose(1, 2).reshape(B * m, Q, d)
        q = xt + pt
        xt = self.norms[0](
            xt + self.dropouts[0](self.inter_attn(q, q, xt, attn_mask=inter_mask, need_weights=False)[0])
        )
        x = xt.view(B, m, Q, d).transpose(1, 2)
        # Intra-instance: sequence over m, one batch entry per (tile, instance).
        xi, pi = x.reshape(B * Q, m, d), pos.reshape(B * Q, m, d)
        q = xi + pi
        xi = self.norms[1](xi + self.dropouts[1](self.intra_attn(q, q, xi, need_weights=False)[0]))
        # Cross-attention: every point query samples around its own reference point.
        xc, pc = xi.view(B, Q * m, d), pos.reshape(B, Q * m, d)
        attended = self.cross_attn(xc + pc, reference.reshape(B, Q * m, 2), features, frames)
        xc = self.norms[2](xc + self.dropouts[2](attended))
        xc = self.norms[3](xc + self.dropouts[3](self.ffn(xc)))
        return xc.view(B, Q, m, d)


class Decoder(nn.Module):
    """Stack of ``DecoderLayer`` with per-layer point regression (Deformable DETR "box refine").

    Each layer i predicts offsets in logit space: ``points_i = sigmoid(reg_i(h_i) + inverse_sigmoid(ref_i))``.
    ``points_i`` (with gradient) is that layer's prediction for the loss; ``points_i.detach()`` is the next
    layer's reference, so each layer learns a correction without back-propagating through earlier refs.
    """

    def __init__(
        self,
        *,
        num_layers: int = 6,
        d_model: int = 256,
        num_heads: int = 8,
        dim_feedforward: int = 512,
        dropout: float = 0.1,
        num_levels: int = 3,
        num_sampling_points: int = 4,
    ) -> None:
        super().__init__()
        self.layers = nn.ModuleList(
            DecoderLayer(
                d_model=d_model,
                num_heads=num_heads,
                dim_feedforward=dim_feedforward,
                dropout=dropout,
                num_levels=num_levels,
                num_sampling_points=num_sampling_points,
            )
            for _ in range(num_layers)
        )
        self.reg_branches = nn.ModuleList(MLP(d_model, d_model, 2, 3) for _ in range(num_layers))
        for reg in self.reg_branches:  # start as "keep the reference": zero correction
            nn.init.zeros_(reg.layers[-1].weight)
            nn.init.zeros_(reg.layers[-1].bias)

    def forward(
        self,
        x: Tensor,
        pos: Tensor,
        reference: Tensor,
        features: list[Tensor],
        inter_mask: Tensor | None = None,
        frames: Tensor | None = None,
    ) -> tuple[list[Tensor], list[Tensor]]:
        """x, pos (B, Q, m, d); reference (B, Q, m, 2) in (0, 1); features per level (B, d, H_l, W_l);
        frames (L, 2, 2) as in ``DecoderLayer``.

        Returns per layer: hidden states (B, Q, m, d) and points (B, Q, m, 2) normalised.
        """
        hidden, points = [], []
        for layer, reg in zip(self.layers, self.reg_branches, strict=True):
            x = layer(x, pos, reference, features, inter_mask, frames)
            refined = (reg(x) + inverse_sigmoid(reference)).sigmoid()
            hidden.append(x)
            points.append(refined)
            reference = refined.detach()
        return hidden, points
