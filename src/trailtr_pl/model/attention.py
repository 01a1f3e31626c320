"""Multi-scale deformable attention (Deformable DETR), pure PyTorch via ``F.grid_sample``.

Each query looks at ``num_sampling_points`` learned locations around its reference point on every feature level
and mixes the bilinearly sampled values with softmax weights predicted from the query. No CUDA kernel:
the sampling is ``grid_sample`` per level, fast enough for the small TrailTR feature maps.

Coordinates: reference points are normalised (u, v) in [0, 1] of the *input grid*, u along columns (x,
width), v along rows (y, height), the convention of ``trailtr_pl.data.tiles``: input pixel (row i,
column j) has its centre at u = (j + 0.5) / W, v = (i + 0.5) / H.

Where a feature cell sits on the input: in a torchvision ResNet every strided layer (7x7/2 conv with
padding 3, 3x3/2 max-pool with padding 1, 3x3/2 or 1x1/2 convs with padding 1 or 0) maps output cell i
to the window centred on its input cell 2i, so a stage of stride s puts cell i on input pixel s*i, not
on the (i + 0.5) * H / H_l - 0.5 that ``grid_sample`` would assume by stretching the level over the input.
On a 60-row grid at stride 8 (8 level rows) the stretched mapping is off by 3.25 input pixels at the top
and by -0.25 at the bottom, so the error cannot be learned as a constant offset. ``sampling_frames``
gives each level the affine map from input (u, v) to ``grid_sample`` coordinates that honours s*i.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import torch
import torch.nn.functional as F
from torch import Tensor, nn


def sampling_frames(input_hw: tuple[int, int], level_hw: Sequence[tuple[int, int]],
                    strides: Sequence[int], device: torch.device | None = None) -> Tensor:
    """(L, 2, 2) affine maps ``g = uv * frame[l, 0] + frame[l, 1]`` from input-normalised (u, v) to level l's
    ``grid_sample`` coordinates (``align_corners=False``, x = u first), such that level cell (i, j) is read
    exactly at input pixel (stride * i, stride * j).

    Derivation per axis (input size N, level size N_l, stride s): u addresses input pixel p = u N - 1/2;
    the level cell on it is x = p / s; ``grid_sample`` reads cell x at g = (2 x + 1) / N_l - 1.
    """
    H, W = input_hw
    frames = []
    for (h, w), s in zip(level_hw, strides, strict=True):
        scale = [2.0 * W / (s * w), 2.0 * H / (s * h)]
        bias = [(1.0 - 1.0 / s) / w - 1.0, (1.0 - 1.0 / s) / h - 1.0]
        frames.append([scale, bias])
    return torch.tensor(frames, dtype=torch.float32, device=device)


def stretched_frames(num_levels: int, device: torch.device | None = None) -> Tensor:
    """(L, 2, 2) frames for levels that span the input edge to edge (g = 2u - 1): maps built for themselves."""
    return torch.tensor([[[2.0, 2.0], [-1.0, -1.0]]] * num_levels, device=device)


def deformable_sample(values: list[Tensor], grids: Tensor, weights: Tensor) -> Tensor:
    """Weighted sum of bilinear samples; the core of deformable attention.

    Args:
        values: per level (B, heads, d_head, H_l, W_l).
        grids: (B, Lq, heads, L, P, 2) ``grid_sample`` coordinates (x, y) in [-1, 1], ``align_corners=False``.
        weights: (B, Lq, heads, L, P), summing to one over (L, P).
    Returns:
        (B, Lq, heads * d_head)
    """
    B, Lq, heads, L, P, _ = grids.shape
    w = weights.permute(0, 2, 1, 3, 4).reshape(B * heads, 1, Lq, L, P)
    out = None
    # Level by level, summing into one (B*heads, d_head, Lq) buffer: no (.., L, P) stack of all samples.
    for level, value in enumerate(values):
        d_head, H, W = value.shape[2:]
        grid = grids[:, :, :, level].permute(0, 2, 1, 3, 4).reshape(B * heads, Lq, P, 2)
        sampled = F.grid_sample(value.reshape(B * heads, d_head, H, W), grid, mode="bilinear",
                                padding_mode="zeros", align_corners=False)  # (B*heads, d_head, Lq, P)
        term = (sampled * w[..., level, :]).sum(-1)
        out = term if out is None else out + term
    return out.view(B, heads * out.shape[1], Lq).transpose(1, 2)


class MultiScaleDeformableAttention(nn.Module):
    """Deformable cross-attention from queries to a list of feature maps.

    Args:
        d_model: query and value width.
        num_heads: attention heads; each has its own offsets and weights.
        num_levels: number of feature maps passed to ``forward``.
        num_sampling_points: sampling points per head and level.
    """

    def __init__(
        self, *, d_model: int = 256, num_heads: int = 8, num_levels: int = 3, num_sampling_points: int = 4
    ) -> None:
        super().__init__()
        if d_model % num_heads:
            raise ValueError(f"d_model {d_model} not divisible by num_heads {num_heads}")
        self.num_heads, self.num_levels, self.num_sampling_points = num_heads, num_levels, num_sampling_points
        self.sampling_offsets = nn.Linear(d_model, num_heads * num_levels * num_sampling_points * 2)
        self.attention_weights = nn.Linear(d_model, num_heads * num_levels * num_sampling_points)
        self.value_proj = nn.Linear(d_model, d_model)
        self.output_proj = nn.Linear(d_model, d_model)
        self.reset_parameters()

    def reset_parameters(self) -> None:
        # Offsets start as a fixed star: head h points along angle 2*pi*h/heads, its k-th sample k+1
        # pixels out (offsets are in units of the level's pixels), so the heads cover all directions before
        # any learning. Uniform attention weights at start.
        nn.init.zeros_(self.sampling_offsets.weight)
        angles = torch.arange(self.num_heads, dtype=torch.float32) * (2.0 * math.pi / self.num_heads)
        directions = torch.stack([angles.cos(), angles.sin()], dim=-1)
        directions = directions / directions.abs().max(dim=-1, keepdim=True).values  # onto the unit square
        steps = torch.arange(1, self.num_sampling_points + 1, dtype=torch.float32)
        bias = directions[:, None, None, :] * steps[None, None, :, None]  # (heads, 1, P, 2)
        with torch.no_grad():
            self.sampling_offsets.bias.copy_(bias.expand(-1, self.num_levels, -1, -1).reshape(-1))
        nn.init.zeros_(self.attention_weights.weight)
        nn.init.zeros_(self.attention_weights.bias)
        for proj in (self.value_proj, self.output_proj):
            nn.init.xavier_uniform_(proj.weight)
            nn.init.zeros_(proj.bias)

    def forward(self, query: Tensor, reference: Tensor, features: list[Tensor], frames: Tensor | None = None) -> Tensor:
        """query (B, Lq, d), reference (B, Lq, 2) input-normalised (u, v), features per level (B, d, H_l, W_l),
        frames (L, 2, 2) from ``sampling_frames`` (default ``stretched_frames``) -> (B, Lq, d)."""
        if len(features) != self.num_levels:
            raise ValueError(f"expected {self.num_levels} feature levels, got {len(features)}")
        B, Lq, _ = query.shape
        heads, L, P = self.num_heads, self.num_levels, self.num_sampling_points
        if frames is None:
            frames = stretched_frames(L, query.device)
        values = []
        for feature in features:
            d, H, W = feature.shape[1:]
            value = self.value_proj(feature.flatten(2).transpose(1, 2))  # (B, H*W, d)
            values.append(value.transpose(1, 2).reshape(B, heads, d // heads, H, W))
        offsets = self.sampling_offsets(query).view(B, Lq, heads, L, P, 2)
        weights = self.attention_weights(query).view(B, Lq, heads, L * P).softmax(-1).view(B, Lq, heads, L, P)
        # The reference, mapped once per level: (B, Lq, 1, L, 1, 2). Offsets are in pixels of each level, and
        # one level pixel is 2 / (W_l, H_l) in grid_sample units.
        frames = frames.to(query.dtype)
        anchor = reference[:, :, None, :] * frames[:, 0] + frames[:, 1]  # (B, Lq, L, 2)
        pixel = 2.0 / torch.tensor([[f.shape[-1], f.shape[-2]] for f in features], dtype=query.dtype,
                                   device=query.device)  # (L, 2)
        grids = anchor[:, :, None, :, None, :] + offsets * pixel[:, None, :]
        return self.output_proj(deformable_sample(values, grids, weights))
