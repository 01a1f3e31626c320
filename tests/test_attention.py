from __future__ import annotations

import pytest
import torch
from torch import nn

from trailtr_pl.model.attention import (
    MultiScaleDeformableAttention,
    deformable_sample,
    sampling_frames,
    stretched_frames,
)
from trailtr_pl.model.backbone import Backbone

H, W = 8, 16
ROW, COL = 2, 11  # hot pixel, deliberately off-centre and with H != W to catch swapped axes


def hot_map(channels: int = 4) -> torch.Tensor:
    """(1, heads=1, channels, H, W) zeros with a single 1 at (ROW, COL)."""
    value = torch.zeros(1, 1, channels, H, W)
    value[..., ROW, COL] = 1.0
    return value


def uv_grid() -> torch.Tensor:
    """(n, 2) normalised (u, v) at every pixel centre."""
    v, u = torch.meshgrid((torch.arange(H) + 0.5) / H, (torch.arange(W) + 0.5) / W, indexing="ij")
    return torch.stack([u, v], dim=-1).reshape(-1, 2)


def test_sample_peaks_at_hot_pixel_centre():
    uv = uv_grid()
    locations = 2 * uv[None, :, None, None, None, :] - 1  # (1, n, heads, L, P, 2) grid_sample coordinates
    weights = torch.ones(1, len(uv), 1, 1, 1)
    sampled = deformable_sample([hot_map()], locations, weights)  # (1, n, 4)
    best = uv[sampled[0, :, 0].argmax()]
    assert best.tolist() == pytest.approx([(COL + 0.5) / W, (ROW + 0.5) / H])
    assert sampled.max().item() == pytest.approx(1.0)  # exactly at a pixel centre: no bilinear blur
    # Half a pixel to the right the value is shared half-half with the empty neighbour.
    half = torch.tensor([(COL + 1.0) / W, (ROW + 0.5) / H])
    out = deformable_sample([hot_map()], 2 * half.view(1, 1, 1, 1, 1, 2) - 1, torch.ones(1, 1, 1, 1, 1))
    assert out[0, 0, 0].item() == pytest.approx(0.5)


def test_module_reads_the_reference_location():
    d = 4
    attn = MultiScaleDeformableAttention(d_model=d, num_heads=1, num_levels=1, num_sampling_points=1)
    with torch.no_grad():  # identity projections, zero offsets: output = value at the reference point
        for proj in (attn.value_proj, attn.output_proj):
            proj.weight.copy_(torch.eye(d))
            proj.bias.zero_()
        attn.sampling_offsets.bias.zero_()
    uv = uv_grid()[None]  # (1, n, 2)
    out = attn(torch.randn(1, uv.shape[1], d), uv, [hot_map(d)[:, 0]])
    assert uv[0, out[0, :, 0].argmax()].tolist() == pytest.approx([(COL + 0.5) / W, (ROW + 0.5) / H])


def test_offsets_are_in_pixels_of_each_level():
    # A one-pixel offset along +u moves the sample one column on both a fine and a coarse level.
    attn = MultiScaleDeformableAttention(d_model=4, num_heads=1, num_levels=2, num_sampling_points=1)
    with torch.no_grad():
        for proj in (attn.value_proj, attn.output_proj):
            proj.weight.copy_(torch.eye(4))
            proj.bias.zero_()
        attn.sampling_offsets.bias.copy_(torch.tensor([1.0, 0.0, 1.0, 0.0]))
    fine, coarse = torch.zeros(1, 4, H, W), torch.zeros(1, 4, H // 2, W // 2)
    fine[..., ROW, COL + 1] = 1.0
    coarse[..., ROW // 2, COL // 2 + 1] = 1.0
    ref_fine = torch.tensor([[[(COL + 0.5) / W, (ROW + 0.5) / H]]])
    assert attn(torch.zeros(1, 1, 4), ref_fine, [fine, torch.zeros_like(coarse)])[
        0, 0, 0
    ].item() == pytest.approx(0.5)
    ref_coarse = torch.tensor([[[(COL // 2 + 0.5) / (W // 2), (ROW // 2 + 0.5) / (H // 2)]]])
    assert attn(torch.zeros(1, 1, 4), ref_coarse, [torch.zeros_like(fine), coarse])[
        0, 0, 0
    ].item() == pytest.approx(0.5)


@pytest.mark.parametrize("batch", [1, 3])
def test_shapes(batch):
    attn = MultiScaleDeformableAttention(d_model=32, num_heads=4, num_levels=2, num_sampling_points=3)
    features = [torch.randn(batch, 32, 4, 8), torch.randn(batch, 32, 2, 4)]
    out = attn(torch.randn(batch, 10, 32), torch.rand(batch, 10, 2), features)
    assert out.shape == (batch, 10, 32)


def identity_attention(d: int, levels: int) -> MultiScaleDeformableAttention:
    """One head, one point per level, zero offsets, identity projections: output = mean of the level samples."""
    attn = MultiScaleDeformableAttention(d_model=d, num_heads=1, num_levels=levels, num_sampling_points=1)
    with torch.no_grad():
        for proj in (attn.value_proj, attn.output_proj):
            proj.weight.copy_(torch.eye(d))
            proj.bias.zero_()
        attn.sampling_offsets.bias.zero_()
    return attn


def test_resnet_windows_are_centred_so_cell_i_sits_on_input_pixel_stride_times_i():
    # The premise of sampling_frames: every conv and pool of the trunk has kernel 2p + 1 for padding p, so
    # output cell i is centred on input cell stride * i of that layer, and by induction on input pixel s * i.
    backbone = Backbone(name="resnet50", in_channels=7, d_model=32, out_levels=(3, 4, 5))
    layers = [m for m in [*backbone.stem.modules(), *backbone.stages.modules()]
              if isinstance(m, nn.Conv2d | nn.MaxPool2d)]
    assert len(layers) > 20
    for layer in layers:
        kernel, padding = nn.modules.utils._pair(layer.kernel_size), nn.modules.utils._pair(layer.padding)
        assert all(k == 2 * p + 1 for k, p in zip(kernel, padding, strict=True)), layer
    assert backbone.strides == (8, 16, 32)


@pytest.mark.parametrize("stride", [4, 8, 16, 32])
def test_frames_read_each_level_cell_at_its_input_pixel(stride):
    # 60 x 120 input (60 is not a multiple of 8): the level has ceil(60 / s) rows.
    H_in, W_in = 60, 120
    h, w = -(-H_in // stride), -(-W_in // stride)
    attn = identity_attention(4, 1)
    frames = sampling_frames((H_in, W_in), [(h, w)], [stride])
    stretched_errors = []
    for i, j in [(0, 0), (h - 1, w - 1), (h // 2, 1), (1, w // 2)]:
        level = torch.zeros(1, 4, h, w)
        level[..., i, j] = 1.0
        # The input pixel (stride * i, stride * j), addressed at its centre.
        uv = torch.tensor([[[(stride * j + 0.5) / W_in, (stride * i + 0.5) / H_in]]])
        assert attn(torch.zeros(1, 1, 4), uv, [level], frames)[0, 0, 0].item() == pytest.approx(1.0, abs=1e-5)
        stretched_errors.append(1.0 - attn(torch.zeros(1, 1, 4), uv, [level], stretched_frames(1))[0, 0, 0].item())
    assert max(stretched_errors) > 0.1  # the stretched mapping (the old default) misses these cells


def test_stride_one_frames_equal_the_stretched_ones():
    assert torch.allclose(sampling_frames((8, 16), [(8, 16)], [1]), stretched_frames(1))
