"""Inference-time clean-up of one tile's predicted centerlines: Chamfer non-maximum suppression.

A query decoder trained with one-to-one matching should emit each lane once, but a young model often
draws the same lane with two queries; the lower-scored copy is then a false positive at every AP
threshold. Suppression compares lines with the metric's own distance (symmetric Chamfer, in metres)
and only lines heading the same way, so the opposite lane of a narrow road is never suppressed.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor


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
