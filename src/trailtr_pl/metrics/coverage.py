"""Recall by trail coverage: does a model miss the GT lines its trails cover, or the ones they do not?

An HD map keeps a lane whole once trails support half of it (``data.min_support_fraction``), so in a
short recording many GT lines run on past the last trail. ``gt_coverage_and_nearest`` gives, for every
GT line of a tile, the share of its length inside the trail mask and the Chamfer distance to the
nearest predicted line, whatever its score; ``coverage_recall`` turns those into recall per coverage
bucket. AP mixes ranking into the same number; this separates "no evidence" from "wrong place".
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor

from trailtr_pl.metrics.functional import points_in_mask, resample_polylines

COVERAGE_EDGES = (0.0, 0.5, 0.8, 0.95)  # lower edges of the buckets; the last one runs to 1
RECALL_THRESHOLDS_M = (0.5, 1.5)


def share_inside_mask(lines: Tensor, mask: Tensor, resolution_m: float, *, sample_points: int = 100) -> Tensor:
    """(M,) share of each (M, P, 2) tile-metre line's arc length inside ``mask`` (H, W) bool, row 0 = lowest y.

    The line is resampled at ``sample_points`` equally spaced arc lengths and each sample counts alike.
    """
    if len(lines) == 0:
        return lines.new_zeros(0)
    points = resample_polylines(lines.double(), sample_points)
    return points_in_mask(points, mask, resolution_m).float().mean(-1)


def nearest_chamfer(gt: Tensor, pred: Tensor, *, sample_points: int = 100) -> Tensor:
    """(M,) Chamfer distance from each (M, P, 2) GT line to its nearest (N, P', 2) predicted line (inf: none)."""
    if len(gt) == 0:
        return gt.new_zeros(0)
    if len(pred) == 0:
        return gt.new_full((len(gt),), float("inf"))
    a = resample_polylines(gt.double(), sample_points)  # (M, S, 2)
    b = resample_polylines(pred.double(), sample_points)  # (N, S, 2)
    d = torch.cdist(a.reshape(1, -1, 2), b.reshape(1, -1, 2))[0].view(len(a), sample_points, len(b), sample_points)
    gt_to_pred = d.min(dim=3).values.mean(dim=1)  # (M, N)
    pred_to_gt = d.min(dim=1).values.mean(dim=2)  # (M, N)
    return ((gt_to_pred + pred_to_gt) / 2).min(dim=1).values


def gt_coverage_and_nearest(pred_lines: Tensor, gt_lines: Tensor, mask: Tensor,
                            resolution_m: float) -> tuple[np.ndarray, np.ndarray]:
    """For every GT line of one tile: (share inside the trail mask, Chamfer distance to the nearest prediction)."""
    return (share_inside_mask(gt_lines, mask, resolution_m).cpu().numpy(),
            nearest_chamfer(gt_lines, pred_lines).cpu().numpy())


def coverage_recall(shares: np.ndarray, nearest_m: np.ndarray, *, edges: Sequence[float] = COVERAGE_EDGES,
                    thresholds_m: Sequence[float] = RECALL_THRESHOLDS_M) -> list[dict[str, float | None]]:
    """One row per coverage bucket [edges[i], edges[i+1]) (the last one includes 1): GT lines in it and the
    share of them with a prediction within each threshold (``recall@<t>``, None for an empty bucket, so
    the rows stay valid JSON)."""
    shares, nearest_m = np.asarray(shares, dtype=np.float64), np.asarray(nearest_m, dtype=np.float64)
    uppers = list(edges[1:]) + [np.inf]
    rows = []
    for low, high in zip(edges, uppers, strict=True):
        chosen = (shares >= low) & (shares < high)
        row: dict[str, float | None] = {"low": float(low), "high": float(min(high, 1.0)), "gt_lines": int(chosen.sum())}
        for t in thresholds_m:
            row[f"recall@{t:g}"] = float(np.mean(nearest_m[chosen] <= t)) if chosen.any() else None
        rows.append(row)
    return rows
