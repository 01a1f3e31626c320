"""``metrics.ceiling``: GT lines cut to the trail mask (against a loop over the definition) and moved onto the ridge."""

from __future__ import annotations

import math

import pytest
import torch

from trailtr_pl.evaluation import ceiling_predictor
from trailtr_pl.grid import GridSpec
from trailtr_pl.metrics.ceiling import RidgeSettings, longest_inside_stretch, trail_ceiling_lines
from trailtr_pl.metrics.functional import resample_polylines

RESOLUTION = 0.5
H, W = 20, 40  # a 20 m x 10 m tile


def _reference_stretches(lines: torch.Tensor, mask: torch.Tensor, resolution: float, num_points: int,
                         dense_points: int = 200) -> tuple[list[torch.Tensor], list[bool]]:
    """Per line: dense samples, then a plain loop over them for the runs inside the mask (cells looked up by
    hand), the longest run (the first of equal ones) resampled, or nothing for a run under two samples."""
    height, width = mask.shape
    out, kept = [], []
    for line in lines:
        dense = resample_polylines(line[None].double(), dense_points)[0]
        inside = []
        for x, y in dense.tolist():
            col = math.floor((x + width * resolution / 2) / resolution)
            row = math.floor((y + height * resolution / 2) / resolution)
            inside.append(0 <= col < width and 0 <= row < height and bool(mask[row, col]))
        runs, start = [], None
        for k, flag in enumerate([*inside, False]):
            if flag and start is None:
                start = k
            elif not flag and start is not None:
                runs.append((start, k))
                start = None
        best = max(runs, key=lambda r: r[1] - r[0], default=(0, 0))  # max keeps the first of equal runs
        if best[1] - best[0] < 2:
            kept.append(False)
            continue
        kept.append(True)
        out.append(resample_polylines(dense[best[0]:best[1]][None], num_points)[0])
    return out, kept


def _random_lines(generator: torch.Generator, n: int) -> torch.Tensor:
    start = (torch.rand(n, 1, 2, generator=generator) - 0.5) * torch.tensor([24.0, 12.0])
    steps = torch.randn(n, 5, 2, generator=generator) * 3.0
    return torch.cat([start, start + steps.cumsum(1)], dim=1)  # (n, 6, 2), some reaching off the tile


def test_longest_inside_stretch_matches_a_loop_over_the_definition():
    generator = torch.Generator().manual_seed(0)
    for trial in range(20):
        mask = torch.rand(H, W, generator=generator) < 0.25
        # Blobs rather than speckle, so that lines cross long runs and several of them.
        mask = torch.nn.functional.max_pool2d(mask[None, None].float(), 5, stride=1, padding=2)[0, 0] > 0
        lines = _random_lines(generator, 12)
        stretches, kept = longest_inside_stretch(lines, mask, RESOLUTION, num_points=20)
        expected, expected_kept = _reference_stretches(lines, mask, RESOLUTION, 20)
        assert kept.tolist() == expected_kept, trial
        assert stretches.shape == (sum(expected_kept), 20, 2)
        for got, want in zip(stretches, expected, strict=True):
            torch.testing.assert_close(got.double(), want, atol=1e-5, rtol=0)  # float32 output


def test_a_line_half_on_the_trails_keeps_that_half_and_a_line_off_them_is_dropped():
    mask = torch.zeros(H, W, dtype=torch.bool)
    mask[:, :20] = True  # x < 0 m
    lines = torch.tensor([[[-8.0, 1.0], [8.0, 1.0]],     # half inside
                          [[-8.0, -2.0], [-2.0, -2.0]],  # wholly inside
                          [[2.0, 3.0], [9.0, 3.0]]])     # wholly outside
    stretches, kept = longest_inside_stretch(lines, mask, RESOLUTION, num_points=5)
    assert kept.tolist() == [True, True, False]
    half = stretches[0]
    assert half[0].tolist() == pytest.approx([-8.0, 1.0])
    assert -0.1 < half[-1, 0].item() < 0.0 and half[-1, 1].item() == pytest.approx(1.0)  # ends at the mask's edge
    torch.testing.assert_close(stretches[1], resample_polylines(lines[1:2], 5)[0])
    empty, none = longest_inside_stretch(lines[:0], mask, RESOLUTION, num_points=5)
    assert empty.shape == (0, 5, 2) and none.shape == (0,)


def _ridge_grid(ridge_y: float, bins: int = 4) -> torch.Tensor:
    """(bins + 1, H, W): every direction channel a Gaussian ridge along y = ridge_y, speed channel 0."""
    y = -H * RESOLUTION / 2 + (torch.arange(H) + 0.5) * RESOLUTION
    profile = torch.exp(-((y - ridge_y) ** 2) / (2 * 0.6 ** 2))
    grid = torch.zeros(bins + 1, H, W)
    grid[:bins] = profile[:, None]
    return grid


def test_on_the_ridge_the_stretch_moves_onto_the_trails_and_without_it_stays():
    grid = _ridge_grid(0.25)  # on a row of cell centres: bilinear sampling keeps a ridge's peak on them
    mask = torch.ones(H, W, dtype=torch.bool)
    mask[:, 30:] = False  # trails end at x = 5 m
    gt = torch.tensor([[[-9.0, -0.45], [9.0, -0.45]]])  # the map's centre 0.7 m off the trails' ridge
    common = dict(resolution_m=RESOLUTION, tile_size_m=(20.0, 10.0), bins=4, num_points=10)
    reach = trail_ceiling_lines(grid, gt, mask, ridge=None, **common)
    on_ridge = trail_ceiling_lines(grid, gt, mask, ridge=RidgeSettings(), **common)
    assert reach.shape == on_ridge.shape == (1, 10, 2)
    assert reach[0, :, 1].tolist() == pytest.approx([-0.45] * 10)
    assert 4.9 < reach[0, -1, 0].item() < 5.0  # cut where the trails end
    assert on_ridge[0, :, 1].tolist() == pytest.approx([0.25] * 10, abs=0.03)
    torch.testing.assert_close(on_ridge[..., 0], reach[..., 0], atol=1e-4, rtol=0)  # moved only sideways


def test_ceiling_predictor_scores_every_drawn_line_one():
    grid_spec = GridSpec(tile_width_m=20.0, tile_height_m=10.0, resolution_m=RESOLUTION, bins=4, num_points=10)
    mask = torch.ones(H, W, dtype=torch.bool)
    mask[:, :10] = False
    batch = {"grid": _ridge_grid(0.0)[None].repeat(2, 1, 1, 1),
             "gt_points": [resample_polylines(torch.tensor([[[-9.0, 0.0], [9.0, 0.0]], [[-9.0, 3.0], [-6.0, 3.0]]]), 10),
                           torch.zeros(0, 10, 2)],
             "mask": [mask, mask]}
    preds = ceiling_predictor(grid_spec, RidgeSettings(), torch.device("cpu"))(batch)
    assert [len(p["lines"]) for p in preds] == [1, 0]  # the short line lies where no trail is
    assert preds[0]["scores"].tolist() == [1.0]
    assert preds[0]["lines"][0, 0, 0].item() == pytest.approx(-5.0, abs=0.1)
