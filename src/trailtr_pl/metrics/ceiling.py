"""What a model that follows the trails exactly could score: the GT lines cut to the trails, then on the ridge.

A line read off trails reaches only as far as the trails do, and lies where they are densest, not where
the HD map puts the lane centre. Real recordings are short, so many GT lines run on past their trails
(``metrics.coverage``), and real drivers and tracked boxes sit off the mapped centre by tenths of a
metre. Both cap every trail-based model, learned or rule-based, below 100 AP, and by a different amount
on each dataset.

``longest_inside_stretch`` keeps the longest stretch of each GT line inside the trail mask;
``trail_ceiling_lines`` can also move it onto the direction-matched density ridge the way the model's
post-processing does (``model.postprocess.snap_to_ridge``). Scored against the full GT lines, each at
score 1, they are two ceilings of a dataset: "as far as the trails reach" and "as far and where the
trails are", against which a model's AP can be read.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from trailtr_pl.metrics.functional import points_in_mask, resample_polylines


@dataclass(frozen=True)
class RidgeSettings:
    """``snap_to_ridge``'s window (+- metres), nearest-peak ratio (None: highest peak) and gap filling."""

    search_m: float = 1.25
    nearest_ratio: float | None = 0.3
    fill_gaps: bool = True


def longest_inside_stretch(lines: Tensor, mask: Tensor, resolution_m: float, *, num_points: int,
                           dense_points: int = 200) -> tuple[Tensor, Tensor]:
    """The longest stretch of each line inside ``mask``, resampled.

    Args:
        lines: (N, P, 2) tile metres.
        mask: (H, W) bool trail mask of the tile (``metrics.functional.points_in_mask`` convention).
        resolution_m: metres per mask cell.
        num_points: m, points of each output line.
        dense_points: D, equally spaced arc-length samples of each line that are tested against the mask.

    Returns:
        (K, m, 2) the stretches (the polyline through the longest run of consecutive samples inside the mask,
        resampled by arc length; the first such run on a tie), and (N,) bool, which lines have one: a run of
        at least two samples. Lines without one are left out.
    """
    if len(lines) == 0:
        return lines.new_zeros(0, num_points, 2), torch.zeros(0, dtype=torch.bool, device=lines.device)
    dense = resample_polylines(lines.double(), dense_points)  # (N, D, 2)
    inside = points_in_mask(dense, mask, resolution_m)  # (N, D)
    index = torch.arange(dense_points, device=lines.device).expand_as(inside)
    last_outside = torch.where(inside, torch.full_like(index, -1), index).cummax(dim=-1).values
    run_length = torch.where(inside, index - last_outside, torch.zeros_like(index))  # the run ending at each sample
    length, end = run_length.max(dim=-1)  # max returns the first maximum: the first run on a tie
    kept = length >= 2
    start = (end - length + 1)[kept]
    # The run's samples, then its last sample repeated: zero-length segments add no arc length.
    take = torch.minimum(start[:, None] + index[kept], end[kept][:, None])  # (K, D)
    stretch = dense[kept].gather(1, take[..., None].expand(-1, -1, 2))
    return resample_polylines(stretch, num_points).to(lines.dtype), kept


def trail_ceiling_lines(grid: Tensor, lines: Tensor, mask: Tensor, *, resolution_m: float,
                        tile_size_m: tuple[float, float], bins: int, num_points: int,
                        ridge: RidgeSettings | None) -> Tensor:
    """A tile's GT lines as a trail-faithful model would draw them at best.

    Args:
        grid: (C, H, W) the tile's trail grid, direction channels first.
        lines: (N, P, 2) the tile's GT lines in tile metres. mask: (H, W) its trail mask.
        resolution_m, tile_size_m, bins, num_points: the grid's cell size, tile size (W, H metres),
            direction channels and points per line.
        ridge: None: the stretches inside the mask as they are; else also snapped onto the ridge.

    Returns:
        (K, m, 2) tile metres, K <= N (lines with no stretch inside the mask are left out).
    """
    from trailtr_pl.model.postprocess import snap_to_ridge

    stretches, _ = longest_inside_stretch(lines, mask, resolution_m, num_points=num_points)
    if ridge is None or len(stretches) == 0:
        return stretches
    scale = stretches.new_tensor(tile_size_m).to(grid.dtype)
    normalised = (stretches.to(grid.dtype) + scale / 2) / scale
    snapped, _ = snap_to_ridge(grid[None], normalised[None], bins, scale, search_m=ridge.search_m,
                               nearest_ratio=ridge.nearest_ratio, fill_gaps=ridge.fill_gaps)
    return (snapped[0] * scale - scale / 2).to(lines.dtype)
