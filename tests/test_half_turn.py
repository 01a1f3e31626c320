from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import torch

from helpers import two_small_towns
from trailtr_pl.data.raster import rasterise
from trailtr_pl.data.tiles import Tile
from trailtr_pl.model.half_turn import fuse_views, pair_lines, turn_grid, unturn_points

SMALL = dict(width_m=30.0, height_m=15.0, resolution_m=0.5)


@pytest.mark.parametrize("bins", [1, 4, 6])
def test_turned_grid_is_the_grid_of_the_turned_tile(bins: int) -> None:
    town = two_small_towns()[0]
    centres = town.trail_points[np.random.default_rng(bins).choice(len(town.trail_points), 3)]
    for (cx, cy), theta in zip(centres.tolist(), (0.0, 0.7, -2.5), strict=True):
        grid = rasterise(town.segments, Tile(cx, cy, theta, **SMALL), bins=bins, sigma=1.0)
        turned = rasterise(town.segments, Tile(cx, cy, theta + math.pi, **SMALL), bins=bins, sigma=1.0)
        assert grid[:bins].sum() > 0
        mine = turn_grid(torch.from_numpy(grid)[None], bins)[0].numpy()
        np.testing.assert_allclose(mine, turned, atol=1e-4)


def test_odd_bin_counts_cannot_turn() -> None:
    with pytest.raises(ValueError, match="even number of direction bins"):
        turn_grid(torch.zeros(1, 4, 8, 8), 3)


def test_unturn_is_its_own_inverse_and_keeps_driving_order() -> None:
    points = torch.rand(2, 3, 5, 2)
    assert torch.allclose(unturn_points(unturn_points(points)), points)
    # A line driving +u on the turned tile drives -u on the original one, points in the same order.
    line = torch.tensor([[0.1, 0.5], [0.5, 0.5], [0.9, 0.5]])
    assert torch.all(torch.diff(unturn_points(line)[:, 0]) < 0)


def pair_lines_reference(lines_a: np.ndarray, lines_b: np.ndarray, max_distance_m: float) -> set[tuple[int, int]]:
    """Every one-to-one assignment of a's lines to b's (len(a) <= len(b)) tried; the cheapest kept."""
    distance = np.array([[np.linalg.norm(a - b, axis=-1).mean() for b in lines_b] for a in lines_a])
    capped = np.minimum(distance, 2 * max_distance_m)
    best = min(itertools.permutations(range(len(lines_b)), len(lines_a)),
               key=lambda cols: sum(capped[i, j] for i, j in enumerate(cols)))
    return {(i, j) for i, j in enumerate(best) if distance[i, j] <= max_distance_m}


def test_pairing_matches_the_exhaustive_reference() -> None:
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.uniform(0, 6, (4, 5, 2))
        b = np.concatenate([a[rng.permutation(4)[:3]] + rng.normal(0, 0.6, (3, 5, 2)), rng.uniform(0, 6, (2, 5, 2))])
        ia, ib = pair_lines(torch.from_numpy(a), torch.from_numpy(b), max_distance_m=1.5)
        assert set(zip(ia.tolist(), ib.tolist(), strict=True)) == pair_lines_reference(a, b, 1.5)


def test_fusion_averages_pairs_and_halves_lone_lines() -> None:
    metres = torch.tensor([30.0, 15.0])
    line = torch.stack([torch.linspace(0.1, 0.9, 5), torch.full((5,), 0.5)], -1)
    a = torch.stack([line, line + torch.tensor([0.0, 0.3])])[None]  # (1, 2, 5, 2)
    b = torch.stack([line + torch.tensor([0.0, 0.02]), line - torch.tensor([0.0, 0.3])])[None]
    points, scores, valid = fuse_views(a, torch.tensor([[0.8, 0.6]]), b, torch.tensor([[0.4, 0.5]]), metres)
    assert points.shape == (1, 4, 5, 2) and valid.tolist() == [[True, True, False, True]]
    # a0 and b0 are 0.3 m apart: one line, score-weighted points, mean score.
    torch.testing.assert_close(points[0, 0], (0.8 * a[0, 0] + 0.4 * b[0, 0]) / 1.2)
    torch.testing.assert_close(scores[0, :2], torch.tensor([0.6, 0.3]))
    torch.testing.assert_close(scores[0, 3], torch.tensor(0.25))
    torch.testing.assert_close(points[0, 1], a[0, 1])
