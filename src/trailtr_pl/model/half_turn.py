"""Half-turn test-time ensemble: decode a tile and the same tile turned by 180 degrees, then fuse.

A tile turned by pi about its centre is the same trails seen upside down, so its grid is the original one
flipped in both axes, with every direction channel j moved to j + n/2 (a heading plus pi falls exactly n/2
bins further on, for even n; see ``headings``). The model's lines on the turned tile, mapped back by
(u, v) -> (1 - u, 1 - v), are a second opinion on the same lanes, and still run in driving order.

Fusion (per tile): the two views' lines are paired one-to-one by mean point-to-point distance (Hungarian,
pairs farther than ``max_distance_m`` apart stay unpaired). A pair becomes one line, its points the
score-weighted mean of the two, its score the mean of the two scores. A line only one view produced keeps
its points and half its score (the other view's score for it is taken as 0). A 180-degree turn is the only
turn that keeps a 60 m x 30 m tile's shape; a mirror image would swap left- and right-hand traffic.
"""

from __future__ import annotations

import torch
from scipy.optimize import linear_sum_assignment
from torch import Tensor


def turn_grid(grid: Tensor, direction_channels: int) -> Tensor:
    """(B, C, H, W) -> the grid of the same tiles turned by pi: flipped in H and W, direction channel j
    moved to (j + n/2) mod n; other channels (speed) only flipped."""
    if direction_channels % 2 and direction_channels > 1:
        raise ValueError(f"a half-turn needs an even number of direction bins (or 1), got {direction_channels}")
    turned = grid.flip(-2, -1)
    n = direction_channels
    order = torch.cat([(torch.arange(n, device=grid.device) - n // 2) % n,
                       torch.arange(n, grid.shape[1], device=grid.device)])
    return turned.index_select(1, order)  # output channel j reads input channel j - n/2


def unturn_points(points: Tensor) -> Tensor:
    """(..., 2) normalised (u, v) predicted on a turned tile -> the original tile's frame."""
    return 1.0 - points


def pair_lines(lines_a: Tensor, lines_b: Tensor, max_distance_m: float) -> tuple[Tensor, Tensor]:
    """(Qa, m, 2), (Qb, m, 2) metres -> (P,), (P,) long indices of one-to-one pairs with mean point-to-point
    distance at most ``max_distance_m``, chosen to minimise the summed distance (Hungarian)."""
    distance = (lines_a[:, None] - lines_b[None]).norm(dim=-1).mean(-1)  # (Qa, Qb)
    cost = distance.clamp(max=max_distance_m * 2).cpu().numpy()
    rows, cols = linear_sum_assignment(cost)
    close = distance.cpu().numpy()[rows, cols] <= max_distance_m
    return (torch.as_tensor(rows[close], dtype=torch.long, device=lines_a.device),
            torch.as_tensor(cols[close], dtype=torch.long, device=lines_a.device))


def fuse_views(points_a: Tensor, scores_a: Tensor, points_b: Tensor, scores_b: Tensor, tile_metres: Tensor,
               max_distance_m: float = 1.5) -> tuple[Tensor, Tensor, Tensor]:
    """Two views' lines of the same tiles -> fused lines.

    Args:
        points_a, points_b: (B, Q, m, 2) normalised (u, v), both in the original tile's frame.
        scores_a, scores_b: (B, Q) scores in [0, 1].
        tile_metres: (2,) metres per normalised unit, for the pairing distance.
    Returns:
        points (B, 2Q, m, 2), scores (B, 2Q), valid (B, 2Q) bool: slot q < Q holds line q of view a (fused
        with its partner, if it has one); slot Q + q holds line q of view b when it has no partner.
    """
    B, Q = scores_a.shape
    points = torch.cat([points_a, points_b], dim=1).clone()
    scores = torch.cat([scores_a, scores_b], dim=1) / 2
    valid = torch.ones(B, 2 * Q, dtype=torch.bool, device=scores_a.device)
    for b in range(B):
        ia, ib = pair_lines(points_a[b] * tile_metres, points_b[b] * tile_metres, max_distance_m)
        wa, wb = scores_a[b, ia, None, None], scores_b[b, ib, None, None]
        weight = (wa + wb).clamp_min(1e-12)
        points[b, ia] = (wa * points_a[b, ia] + wb * points_b[b, ib]) / weight
        scores[b, ia] = (scores_a[b, ia] + scores_b[b, ib]) / 2
        valid[b, Q + ib] = False
    return points, scores, valid

