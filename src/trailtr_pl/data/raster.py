"""The trail grid (paper section 3.1): vehicle trails rasterised into direction-binned count channels.

A trail contributes one *segment* per pair of consecutive observations (never across trails). In the
tile frame a segment from a to b has yaw ``phi = atan2(b - a)`` (the displacement, not the recorded
heading: reversing vehicles and noisy yaw columns then still count in their direction of travel; the
trail's yaw column is only used when the displacement is shorter than ``_MIN_DISPLACEMENT_M``).
``phi`` lies in (-pi, pi] (atan2's -pi is the same direction as pi) and falls in direction bin j
(0-based) when ``phi`` is in ``(-pi + j * 2pi/n, -pi + (j + 1) * 2pi/n]``.

Footprint: the rectangle swept by the vehicle along the segment, the segment's length long and the
vehicle's width wide, centred on the segment. A cell is *covered* when its centre ``c`` satisfies
``0 <= (c - a) . u < |b - a|`` and ``|(c - a) x u| <= width / 2`` (u the unit direction): half-open
along the trail, so consecutive segments of one trail partition it and a straight pass adds exactly 1
to each cell it crosses, whatever the sampling rate. The width is at least ``min_footprint_m`` (the
cell size by default): a band one cell wide always contains cell centres, so bicycles are not lost
between rows. Every covered cell gets +1 in its direction channel, once per segment.

Speed channel: mean speed of the segments covering a cell (a segment's speed is the mean of its two
endpoint speeds), 0 where none. Segments slower than ``min_speed_mps`` are skipped (parked cars).

Smoothing: a Gaussian of std ``sigma`` cells per channel (``mode="constant"``: no mass reflected at the
tile border). The speed channel smooths the speed sum and the count separately and divides, so it stays
a (locally weighted) mean speed instead of fading at trail edges. Optional ``log1p`` of the counts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.ndimage import gaussian_filter, maximum_filter

from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import PAPER_GRID, GridSpec, Normalise

_MIN_DISPLACEMENT_M = 1e-6
DEFAULT_WIDTH_M = 1.8
_P = PAPER_GRID


@dataclass(frozen=True)
class RasterSettings:
    """Keyword arguments of ``rasterise`` / ``rasterise_with_mask``: the raster part of a ``GridSpec``."""

    bins: int
    speed_channel: bool
    sigma: float
    min_speed_mps: float
    normalise: Normalise
    min_footprint_m: float | None
    speed_scale_mps: float

    @classmethod
    def of_grid(cls, grid: GridSpec) -> RasterSettings:
        return cls(bins=grid.bins, speed_channel=grid.speed_channel, sigma=grid.sigma,
                   min_speed_mps=grid.min_speed_mps, normalise=grid.normalise, min_footprint_m=grid.min_footprint_m,
                   speed_scale_mps=grid.speed_scale_mps)

    @property
    def channels(self) -> int:
        return self.bins + int(self.speed_channel)


@dataclass(frozen=True)
class Segments:
    """Trail segments in the world frame; all arrays have length S."""

    start: np.ndarray  # (S, 2) float64
    end: np.ndarray  # (S, 2) float64
    yaw: np.ndarray  # (S,) float64 world heading from the yaw column, used for ~zero displacements
    speed: np.ndarray  # (S,) float64 m/s
    width: np.ndarray  # (S,) float64 vehicle width, m
    trail: np.ndarray  # (S,) int64 index of the trail (into the dataset's trail ids)
    # (S,) float64 time of each segment's start, s (None where no step needs it: map blocks)
    time: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.speed)

    def take(self, index: np.ndarray) -> Segments:
        """The segments at ``index`` (int indices or bool mask)."""
        return Segments(self.start[index], self.end[index], self.yaw[index], self.speed[index],
                        self.width[index], self.trail[index], None if self.time is None else self.time[index])


def segments_from_trails(trails: pd.DataFrame, *, min_speed_mps: float = 0.0,
                         max_length_m: float | None = None) -> tuple[Segments, np.ndarray]:
    """Segments between consecutive rows of each trail.

    Args:
        trails: the format's trail table, sorted by (trail_id, t).
        min_speed_mps: drop slower segments (``rasterise`` would skip them anyway).
        max_length_m: drop longer segments: a jump that long is a tracking gap, not a drive.

    Returns:
        The segments and the (T,) trail ids that ``Segments.trail`` indexes.
    """
    codes, trail_ids = pd.factorize(trails["trail_id"], sort=False)
    xy = trails[["x", "y"]].to_numpy(np.float64)
    same_trail = codes[1:] == codes[:-1]
    first = np.flatnonzero(same_trail)
    second = first + 1
    start, end = xy[first], xy[second]
    length = np.hypot(*(end - start).T)

    speed_col = trails["speed"].to_numpy(np.float64)
    endpoint_speed = np.stack([speed_col[first], speed_col[second]])
    known = np.isfinite(endpoint_speed)
    t = trails["t"].to_numpy(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        speed = np.where(known, endpoint_speed, 0.0).sum(axis=0) / known.sum(axis=0)
        # Both endpoint speeds unknown: the speed implied by the displacement.
        speed = np.where(known.any(axis=0), speed, length / (t[second] - t[first]))

    yaw_col = trails["yaw"].to_numpy(np.float64)
    yaw = np.where(np.isnan(yaw_col[first]), yaw_col[second], yaw_col[first])
    yaw = np.nan_to_num(yaw, nan=0.0)
    width = trails["width"].to_numpy(np.float64)[first]
    width = np.where(np.isfinite(width) & (width > 0), width, DEFAULT_WIDTH_M)

    keep = speed >= min_speed_mps
    if max_length_m is not None:
        keep &= length <= max_length_m
    segments = Segments(start[keep], end[keep], yaw[keep], speed[keep], width[keep],
                        codes[first][keep].astype(np.int64), t[first][keep])
    return segments, np.asarray(trail_ids, dtype=object)


def bin_upper_edges(bins: int) -> np.ndarray:
    """(bins,) upper edges of the direction bins; the last is exactly pi."""
    edges = -np.pi + np.arange(1, bins + 1) * (2 * np.pi / bins)
    edges[-1] = np.pi
    return edges


def yaw_bins(phi: np.ndarray, bins: int) -> np.ndarray:
    """(S,) yaw (rad, [-pi, pi]) -> (S,) 0-based direction bin; -pi counts as pi (last bin)."""
    phi = np.where(phi <= -np.pi, np.pi, np.asarray(phi, dtype=np.float64))
    return np.minimum(np.searchsorted(bin_upper_edges(bins), phi, side="left"), bins - 1)


def segment_yaw(start_t: np.ndarray, end_t: np.ndarray, fallback_yaw_t: np.ndarray) -> np.ndarray:
    """(S, 2), (S, 2), (S,) tile frame -> (S,) yaw of the displacement in (-pi, pi]."""
    delta = end_t - start_t
    phi = np.arctan2(delta[:, 1], delta[:, 0])
    tiny = np.hypot(delta[:, 0], delta[:, 1]) < _MIN_DISPLACEMENT_M
    phi = np.where(tiny, fallback_yaw_t, phi)
    return np.where(phi <= -np.pi, np.pi, phi)


def cell_centres_x(tile: Tile, cols: np.ndarray) -> np.ndarray:
    """Tile-frame x of the centres of columns ``cols``."""
    return -tile.width_m / 2 + (cols + 0.5) * tile.resolution_m


def cell_centres_y(tile: Tile, rows: np.ndarray) -> np.ndarray:
    """Tile-frame y of the centres of rows ``rows``."""
    return -tile.height_m / 2 + (rows + 0.5) * tile.resolution_m


def footprint_cells(start_t: np.ndarray, end_t: np.ndarray, half_width: np.ndarray,
                    tile: Tile) -> tuple[np.ndarray, np.ndarray]:
    """Cells whose centres the segments' rectangles cover (see module docstring), all segments at once.

    Each segment's candidate cells are those of its rectangle's bounding box, generated for all
    segments together with ``np.repeat`` and cumulative offsets, then tested exactly.

    Args:
        start_t, end_t: (S, 2) tile-frame endpoints.
        half_width: (S,) half the footprint width, metres.

    Returns:
        ``segment`` (M,) int64 index of the covering segment and ``cell`` (M,) int64 flat cell index
        ``row * W + col``; each (segment, cell) pair occurs once.
    """
    height, width = tile.shape
    res = tile.resolution_m
    delta = end_t - start_t
    length = np.hypot(delta[:, 0], delta[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        ux = np.where(length > 0, delta[:, 0] / length, 0.0)
        uy = np.where(length > 0, delta[:, 1] / length, 0.0)
    reach_x = half_width * np.abs(uy)
    reach_y = half_width * np.abs(ux)
    # Index ranges of the cell centres inside the bounding box; the tiny slack keeps boundary centres
    # that rounding would drop, the exact test below decides.
    slack = 1e-9
    x_lo = np.minimum(start_t[:, 0], end_t[:, 0]) - reach_x + tile.width_m / 2
    x_hi = np.maximum(start_t[:, 0], end_t[:, 0]) + reach_x + tile.width_m / 2
    y_lo = np.minimum(start_t[:, 1], end_t[:, 1]) - reach_y + tile.height_m / 2
    y_hi = np.maximum(start_t[:, 1], end_t[:, 1]) + reach_y + tile.height_m / 2
    col_lo = np.maximum(np.ceil((x_lo - slack) / res - 0.5), 0).astype(np.int64)
    col_hi = np.minimum(np.floor((x_hi + slack) / res - 0.5), width - 1).astype(np.int64)
    row_lo = np.maximum(np.ceil((y_lo - slack) / res - 0.5), 0).astype(np.int64)
    row_hi = np.minimum(np.floor((y_hi + slack) / res - 0.5), height - 1).astype(np.int64)
    n_cols = np.maximum(col_hi - col_lo + 1, 0)
    n_rows = np.maximum(row_hi - row_lo + 1, 0)
    n_cand = np.where(length > 0, n_cols * n_rows, 0)

    segment = np.repeat(np.arange(len(length)), n_cand)
    local = np.arange(len(segment)) - np.repeat(np.cumsum(n_cand) - n_cand, n_cand)
    seg_cols = n_cols[segment]
    col = col_lo[segment] + local % seg_cols
    row = row_lo[segment] + local // seg_cols

    dx = cell_centres_x(tile, col) - start_t[segment, 0]
    dy = cell_centres_y(tile, row) - start_t[segment, 1]
    seg_ux, seg_uy = ux[segment], uy[segment]
    along = dx * seg_ux + dy * seg_uy
    across = dy * seg_ux - dx * seg_uy
    hit = (along >= 0) & (along < length[segment]) & (np.abs(across) <= half_width[segment])
    return segment[hit], row[hit] * width + col[hit]


def _segments_near_tile(start_t: np.ndarray, end_t: np.ndarray, half_width: np.ndarray,
                        tile: Tile) -> np.ndarray:
    """(S,) bool: segments whose padded bounding box overlaps the tile (a cheap prefilter)."""
    lo = np.minimum(start_t, end_t) - half_width[:, None]
    hi = np.maximum(start_t, end_t) + half_width[:, None]
    half = np.array([tile.width_m / 2, tile.height_m / 2])
    return np.all((hi >= -half) & (lo <= half), axis=1)


def accumulate(segments: Segments, tile: Tile, *, bins: int = 6, min_speed_mps: float = 1.0,
               min_footprint_m: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Unsmoothed footprint counts per direction bin and the speed sum.

    Returns:
        counts (bins, H, W) float32 and speed_sum (H, W) float32.
    """
    height, width = tile.shape
    min_width = tile.resolution_m if min_footprint_m is None else min_footprint_m
    moving = segments.speed >= min_speed_mps
    start_t = tile.world_to_tile(segments.start[moving])
    end_t = tile.world_to_tile(segments.end[moving])
    half_width = np.maximum(segments.width[moving], min_width) / 2
    near = _segments_near_tile(start_t, end_t, half_width, tile)
    start_t, end_t, half_width = start_t[near], end_t[near], half_width[near]
    speed = segments.speed[moving][near]
    fallback = tile.world_yaw_to_tile(segments.yaw[moving][near])

    direction = yaw_bins(segment_yaw(start_t, end_t, fallback), bins)
    segment, cell = footprint_cells(start_t, end_t, half_width, tile)
    cells = height * width
    counts = np.bincount(direction[segment] * cells + cell, minlength=bins * cells)
    speed_sum = np.bincount(cell, weights=speed[segment], minlength=cells)
    return (counts.reshape(bins, height, width).astype(np.float32),
            speed_sum.reshape(height, width).astype(np.float32))


def rasterise_with_mask(segments: Segments, tile: Tile, *, bins: int = _P.bins, speed_channel: bool = _P.speed_channel,
                        sigma: float = _P.sigma, min_speed_mps: float = _P.min_speed_mps,
                        normalise: Normalise = _P.normalise, min_footprint_m: float | None = _P.min_footprint_m,
                        speed_scale_mps: float = _P.speed_scale_mps) -> tuple[np.ndarray, np.ndarray]:
    """The trail grid of one tile and its trail mask.

    ``speed_scale_mps`` divides the speed channel, so that it can be brought to the scale of the
    smoothed counts (1 keeps metres per second, the paper's channel).

    Returns:
        grid (C, H, W) float32 with C = bins + speed_channel (direction channels in bin order, then
        mean speed / speed_scale_mps), and mask (H, W) bool: cells covered by any footprint before smoothing, dilated by
        ``ceil(sigma)`` cells (3 x 3 square steps) so it spans the smoothed support's core.
    """
    if bins < 1:
        raise ValueError(f"bins must be >= 1, got {bins}")
    if not speed_scale_mps > 0:
        raise ValueError(f"speed_scale_mps must be > 0, got {speed_scale_mps}")
    if normalise not in ("none", "log1p"):
        raise ValueError(f"normalise must be 'none' or 'log1p', got {normalise!r}")
    counts, speed_sum = accumulate(segments, tile, bins=bins, min_speed_mps=min_speed_mps,
                                   min_footprint_m=min_footprint_m)
    mask = counts.sum(axis=0) > 0
    # One filter call for all channels; the smoothed total count is the sum of the smoothed direction
    # channels (the filter is linear), so it needs no filter of its own.
    stack = np.concatenate([counts, speed_sum[None]]) if speed_channel else counts
    if sigma > 0:
        stack = gaussian_filter(stack, sigma=(0, sigma, sigma), mode="constant")
        reach = int(np.ceil(sigma))
        # ceil(sigma) dilations by a 3 x 3 square = one square maximum filter of side 2 ceil(sigma) + 1.
        mask = maximum_filter(mask, size=2 * reach + 1, mode="constant", cval=False)
    counts = stack[:bins]
    channels = [np.log1p(counts) if normalise == "log1p" else counts]
    if speed_channel:
        total = counts.sum(axis=0)
        speed = np.divide(stack[bins], total, out=np.zeros_like(total), where=total > 1e-6)
        channels.append(speed[None] / np.float32(speed_scale_mps) if speed_scale_mps != 1 else speed[None])
    return np.concatenate(channels, axis=0).astype(np.float32, copy=False), mask


def rasterise(segments: Segments, tile: Tile, *, bins: int = _P.bins, speed_channel: bool = _P.speed_channel,
              sigma: float = _P.sigma, min_speed_mps: float = _P.min_speed_mps, normalise: Normalise = _P.normalise,
              min_footprint_m: float | None = _P.min_footprint_m, speed_scale_mps: float = _P.speed_scale_mps,
              ) -> np.ndarray:
    """(C, H, W) float32 trail grid of one tile; see ``rasterise_with_mask``."""
    grid, _ = rasterise_with_mask(segments, tile, bins=bins, speed_channel=speed_channel, sigma=sigma,
                                  min_speed_mps=min_speed_mps, normalise=normalise,
                                  min_footprint_m=min_footprint_m, speed_scale_mps=speed_scale_mps)
    return grid
