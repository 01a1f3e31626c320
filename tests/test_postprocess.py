"""Chamfer NMS of one tile's lines, against a plain loop over the definition."""

from __future__ import annotations

import torch

from trailtr_pl.model.postprocess import chamfer_nms, densify, pairwise_chamfer


def line(y: float, x0: float = -10.0, x1: float = 10.0, m: int = 20) -> torch.Tensor:
    x = torch.linspace(x0, x1, m)
    return torch.stack([x, torch.full_like(x, y)], -1)


def reference_chamfer(a: torch.Tensor, b: torch.Tensor) -> float:
    a_to_b = sum(min(float((p - q).norm()) for q in b) for p in a) / len(a)
    b_to_a = sum(min(float((p - q).norm()) for q in a) for p in b) / len(b)
    return (a_to_b + b_to_a) / 2


def test_pairwise_chamfer_matches_the_definition():
    torch.manual_seed(0)
    lines = torch.randn(4, 6, 2) * 5
    fast = pairwise_chamfer(lines)
    for i in range(4):
        for j in range(4):
            assert abs(float(fast[i, j]) - reference_chamfer(lines[i], lines[j])) < 1e-4


def test_duplicates_are_suppressed_neighbours_and_opposite_lanes_kept():
    lines = torch.stack([
        line(0.0),                          # best
        line(0.3),                          # a copy 0.3 m off: suppressed
        line(3.5),                          # the next lane: kept
        line(0.2).flip(0),                  # the opposite direction on the same spot: kept
        line(0.0, x0=-10, x1=0),            # half of the best line: Chamfer 2.5 m away: kept
    ])
    keep = chamfer_nms(lines, torch.tensor([0.9, 0.8, 0.7, 0.6, 0.5]), max_distance_m=1.0)
    assert keep.tolist() == [True, False, True, True, True]
    # The order is the score order: the copy survives when it scores higher.
    keep = chamfer_nms(lines, torch.tensor([0.8, 0.9, 0.7, 0.6, 0.5]), max_distance_m=1.0)
    assert keep.tolist() == [False, True, True, True, True]


def test_densify_keeps_ends_and_interpolates():
    dense = densify(line(1.0, m=3)[None], 5)[0]
    assert torch.allclose(dense[:, 0], torch.tensor([-10.0, -5.0, 0.0, 5.0, 10.0]))
    assert torch.allclose(dense[:, 1], torch.ones(5))


def reference_support(grid: torch.Tensor, line: torch.Tensor, bins: int, metres: torch.Tensor) -> list[float]:
    """Point by point: bilinear density (pixel centres at (j + 0.5) / W) of the heading's bin and neighbours."""
    import math

    C, H, W = grid.shape
    values = []
    for k in range(len(line)):
        a, b = (line[0], line[1]) if k == 0 else (line[k - 1], line[k])
        step = (b - a) * metres
        heading = math.atan2(float(step[1]), float(step[0]))
        own = min(max(math.ceil((heading + math.pi) / (2 * math.pi / bins)) - 1, 0), bins - 1)
        x, y = float(line[k, 0]) * W - 0.5, float(line[k, 1]) * H - 0.5
        total = 0.0
        for channel in ((own - 1) % bins, own, (own + 1) % bins):
            for col, row in ((math.floor(x), math.floor(y)), (math.floor(x) + 1, math.floor(y)),
                             (math.floor(x), math.floor(y) + 1), (math.floor(x) + 1, math.floor(y) + 1)):
                weight = (1 - abs(x - col)) * (1 - abs(y - row))
                if 0 <= row < H and 0 <= col < W:
                    total += weight * float(grid[channel, row, col])
        values.append(total)
    return values


def test_trail_support_matches_the_reference_and_rescore_keeps_scores_in_range():
    from trailtr_pl.model.postprocess import rescore, trail_support

    torch.manual_seed(0)
    grid = torch.rand(2, 7, 12, 24) * 3
    points = torch.rand(2, 3, 5, 2) * 1.1 - 0.05  # some points just outside the tile
    metres = torch.tensor([60.0, 30.0])
    fast = trail_support(grid, points, 6, metres)
    for b in range(2):
        for q in range(3):
            assert torch.allclose(fast[b, q], torch.tensor(reference_support(grid[b], points[b, q], 6, metres)),
                                  atol=1e-4)
    scores = torch.rand(2, 3)
    rescored = rescore(scores, fast, 0.5)
    assert (rescored <= scores).all() and (rescored >= 0).all()
    assert torch.equal(rescore(scores, torch.zeros_like(fast), 0.5), torch.zeros_like(scores))
