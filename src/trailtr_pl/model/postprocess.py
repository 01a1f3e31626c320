"""Inference-time clean-up of predicted centerlines: trail-support rescoring and Chamfer NMS.

Rescoring: a line drawn where no trail drove, or against the traffic, has no evidence in the grid the
network was given. ``trail_support`` reads the direction channels under each predicted point (the bin of
the line's own heading and its two neighbours), and ``rescore`` multiplies the score by the mean of
1 - exp(-support / scale) along the line.

A query decoder trained with one-to-one matching should emit each lane once, but a young model often
draws the same lane with two queries; the lower-scored copy is then a false positive at every AP
threshold. Suppression compares lines with the metric's own distance (symmetric Chamfer, in metres)
and only lines heading the same way, so the opposite lane of a narrow road is never suppressed.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import Tensor


def trail_support(grid: Tensor, points: Tensor, bins: int, tile_size_m: Tensor) -> Tensor:
    """Direction-matched trail density under every predicted point.

    Args:
        grid: (B, C, H, W), direction channels first (bin j: headings (-pi + j 2pi/n, -pi + (j+1) 2pi/n]).
        points: (B, Q, m, 2) normalised (u, v). bins: direction channels n.
        tile_size_m: (2,) metres per unit of u and v, so headings are measured in metres.
    Returns:
        (B, Q, m): the density of the bin of the line's heading at each point plus its two neighbours
        (one neighbour each side covers a heading near a bin edge); all bins when n < 3.
    """
    B, Q, m, _ = points.shape
    density = F.grid_sample(grid[:, :bins], points.reshape(B, Q * m, 1, 2) * 2 - 1, mode="bilinear",
                            padding_mode="zeros", align_corners=False).view(B, bins, Q, m)
    if bins < 3:
        return density.sum(1)
    step = torch.diff(points, dim=2) * tile_size_m  # (B, Q, m-1, 2) metres
    step = torch.cat([step[:, :, :1], step], dim=2)  # the first point takes its next edge's heading
    heading = torch.atan2(step[..., 1], step[..., 0])
    own = torch.ceil((heading + math.pi) / (2 * math.pi / bins)).long().sub(1).clamp(0, bins - 1)
    total = torch.zeros_like(heading)
    for shift in (-1, 0, 1):
        total = total + density.gather(1, ((own + shift) % bins)[:, None]).squeeze(1)
    return total


def rescore(scores: Tensor, support: Tensor, scale: float) -> Tensor:
    """(B, Q) scores times the mean over the m points of 1 - exp(-support / scale), support (B, Q, m)."""
    return scores * (1 - torch.exp(-support.clamp(min=0) / scale)).mean(-1)


def densify(lines: Tensor, num_points: int) -> Tensor:
    """(..., m, 2) -> (..., num_points, 2) by linear interpolation along the point index (both ends kept).

    Not arc-length resampling: the decoder's points are roughly evenly spaced, and NMS only needs the gaps
    between a line's points to be small against the suppression distance.
    """
    shape = lines.shape
    flat = lines.reshape(-1, shape[-2], 2).transpose(1, 2)  # (N, 2, m)
    dense = F.interpolate(flat, size=num_points, mode="linear", align_corners=True)
    return dense.transpose(1, 2).reshape(*shape[:-2], num_points, 2)


def pairwise_chamfer(lines: Tensor) -> Tensor:
    """(Q, S, 2) -> (Q, Q) symmetric Chamfer distance (mean nearest-point distance both ways, halved)."""
    d = torch.cdist(lines.flatten(0, 1), lines.flatten(0, 1)).view(len(lines), lines.shape[1], len(lines), -1)
    nearest = d.min(dim=3).values.mean(dim=1)  # (Q, Q): mean over i's points of the distance to line j
    return (nearest + nearest.T) / 2


def pairwise_heading_cosine(lines: Tensor) -> Tensor:
    """(Q, S, 2) -> (Q, Q) cosine between the lines' overall directions (first to last point)."""
    chord = F.normalize(lines[:, -1] - lines[:, 0], dim=-1, eps=1e-6)
    return chord @ chord.T


def chamfer_nms(lines: Tensor, scores: Tensor, *, max_distance_m: float, dense_points: int = 40) -> Tensor:
    """Greedy NMS of one tile's lines in score order.

    Args:
        lines: (Q, m, 2) tile metres. scores: (Q,).
        max_distance_m: a line within this Chamfer distance of a higher-scored kept line heading the same
            way (direction cosine > 0) is suppressed.
    Returns:
        (Q,) bool, True for kept lines.
    """
    Q = len(lines)
    keep = torch.zeros(Q, dtype=torch.bool, device=lines.device)
    if Q == 0:
        return keep
    dense = densify(lines.detach().float(), dense_points)
    close = (pairwise_chamfer(dense) < max_distance_m) & (pairwise_heading_cosine(dense) > 0)
    order = scores.detach().argsort(descending=True, stable=True).tolist()
    close = close.cpu()
    kept: list[int] = []
    for i in order:
        if not kept or not bool(close[i, kept].any()):
            kept.append(i)
    keep[kept] = True
    return keep
