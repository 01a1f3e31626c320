"""Tile samples from trail datasets: trail grid, mask and ground-truth paths of one tile.

Each loaded trail dataset is prepared once (``prepare_trails``): its moving segments, a bucket index over
them so a tile touches only nearby segments, the area augmented tiles are drawn from, and the lane graph
of the lanes the trails support. Two torch datasets read prepared datasets:

- ``GridTileDataset`` (validation, test, and training without augmentation): the fixed, axis-aligned
  ``grid_tiles`` of every dataset, concatenated; index -> tile is deterministic.
- ``RandomTileDataset`` (augmented training): ``tiles_per_epoch`` random tiles per epoch. Sample ``i``
  of epoch ``e`` draws everything (dataset by weight, centre, rotation, kept trails) from a generator
  seeded by ``(seed, e, i)`` alone, so a sample does not depend on the number of workers or on which
  worker renders it. Optional domain randomisation (``data.keep_fraction_scale``, ``data.trail_randomisation``: a log-uniform keep fraction,
  per-trail lateral offset and wander, position jitter and yaw noise) draws from the same generator.

Sample dict (one tile):
    grid (C, H, W) float32; mask (H, W) bool; tile_pose (3,) float64 [cx, cy, theta];
    gt_points (N, m, 2) float32 tile metres; gt_points_norm (N, m, 2) float32 in [0, 1];
    gt_truncated bool; meta {"dataset", "tile_index", "seed", "epoch", "lefthand"}.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import torch
from torch.utils.data import Dataset

from trailtr_pl.data.randomise import (
    KEEP_SCALES,
    RecordingWindow,
    TrailRandomisation,
    TrailVertices,
    randomise_segments,
    sample_keep_fraction,
    trail_vertices,
    window_mask,
)
from trailtr_pl.data.raster import RasterSettings, Segments, rasterise_with_mask, segments_from_trails
from trailtr_pl.data.segment_index import SegmentIndex
from trailtr_pl.data.tiles import SamplingArea, Tile, grid_tiles, points_bounds, sample_tile
from trailtr_pl.format import thin_trails
from trailtr_pl.grid import GridSpec

if TYPE_CHECKING:
    from trailtr_pl.format import TrailDataset


@dataclass(frozen=True)
class TargetSettings:
    """Ground truth: support filter (``support.filter_supported_lanes``) and ``targets.tile_targets`` (whose
    points per line, ``num_points``, come from the ``GridSpec``)."""

    max_paths: int = 200
    min_support_fraction: float = 0.5
    yaw_tolerance_deg: float = 30.0
    support_min_speed_mps: float = 1.0
    # Training tiles that keep a random share of the trails: drop GT lines with less than this share of
    # their length in the kept trails' mask, so no target is left without evidence (None: keep all).
    min_kept_support_fraction: float | None = None


@dataclass
class PreparedTrails:
    """One trail dataset, ready for tiling."""

    name: str
    lefthand: bool
    segments: Segments  # moving segments only
    index: SegmentIndex
    area: SamplingArea  # where augmented tile centres fall
    graph: Any  # targets.LaneGraph of the supported lanes, or None without lanes
    # (S, 2) start points of the moving recorded segments (thinned or not), the occupancy of the fixed tiling.
    trail_points: np.ndarray = field(repr=False, compare=False)
    _vertices: TrailVertices | None = field(default=None, repr=False, compare=False)

    def vertices(self) -> TrailVertices:
        """The segments' shared points (``randomise.trail_vertices``), computed on first use."""
        if self._vertices is None:
            self._vertices = trail_vertices(self.segments)
        return self._vertices


def prepare_trails(dataset: TrailDataset, *, min_speed_mps: float = 1.0, targets: TargetSettings = TargetSettings(),
                   max_segment_m: float = 50.0, area_cell_m: float = 5.0, lane_margin_m: float = 5.0,
                   bucket_m: float = 20.0, trail_interval_s: float | None = None) -> PreparedTrails:
    """Precompute what every tile of ``dataset`` needs (see the module docstring).

    Segments slower than ``min_speed_mps`` are dropped here, as ``rasterise`` would skip them on every
    tile; segments longer than ``max_segment_m`` are tracking gaps. With ``trail_interval_s`` the segments
    join the rows that ``thin_trails`` keeps (``GridSpec.trail_interval_s``); the lanes' trail support, the
    fixed tiling's occupancy and the augmentation area come from every recorded row either way, so thinning
    changes what is drawn, never which tiles and targets there are.
    """
    segments, _ = segments_from_trails(dataset.trails, min_speed_mps=min_speed_mps, max_length_m=max_segment_m)
    if len(segments) == 0:
        raise ValueError(f"{dataset.meta.name}: no moving trail segments")
    # Where tiles are, and where augmented centres fall, is the recording's, thinned or not.
    midpoints, trail_points = (segments.start + segments.end) / 2, segments.start
    if trail_interval_s is not None:
        segments, _ = segments_from_trails(thin_trails(dataset.trails, trail_interval_s), min_speed_mps=min_speed_mps,
                                           max_length_m=max_segment_m)
    graph, lane_xy = None, None
    if dataset.lanes is not None:
        from trailtr_pl.data.support import filter_supported_lanes
        from trailtr_pl.data.targets import LaneGraph
        from trailtr_pl.geometry import sample_polylines

        kept = filter_supported_lanes(dataset.lanes, dataset.trails,
                                      min_support_fraction=targets.min_support_fraction,
                                      yaw_tolerance_deg=targets.yaw_tolerance_deg,
                                      min_speed_mps=targets.support_min_speed_mps)
        graph = LaneGraph(kept)
        if kept:
            lane_xy = sample_polylines([lane.points for lane in kept], area_cell_m / 2).xy
    area = SamplingArea.from_points(midpoints, lane_xy, cell_m=area_cell_m, lane_margin_m=lane_margin_m)
    return PreparedTrails(dataset.meta.name, bool(dataset.meta.lefthand), segments,
                          SegmentIndex(segments, bucket_m), area, graph, trail_points)


def sample_seed(*keys: int) -> int:
    """A 63-bit seed mixing integer keys (numpy's SeedSequence hash: order matters, no collisions by sum)."""
    return int(np.random.SeedSequence([int(k) for k in keys]).generate_state(2, np.uint32).view(np.uint64)[0] >> 1)


def tile_segments(source: PreparedTrails, tile: Tile, *, keep_fraction: float | None = None,
                  rng: np.random.Generator | None = None, randomise: TrailRandomisation | None = None,
                  window: RecordingWindow | None = None) -> Segments:
    """The segments a sample of ``tile`` draws (world frame). An active ``window`` first keeps only the
    segments recorded in a short time window (``randomise.window_mask``); ``keep_fraction`` then keeps that
    share of the tile's trails, whole trails chosen by ``rng``; an active ``randomise`` then perturbs the
    kept trails (with ``rng``, see ``randomise.randomise_segments``), and the segment query is padded by
    how far they can move."""
    active = randomise is not None and randomise.active
    nearby = source.index.query(tile, pad_m=randomise.reach_m) if active else source.index.query(tile)
    if window is not None and window.active and len(nearby):
        assert rng is not None and source.segments.time is not None, "a recording window needs an rng and times"
        nearby = nearby[window_mask(source.segments.time[nearby], rng, window)]
    if keep_fraction is not None and len(nearby):
        assert rng is not None, "keeping a random subset of trails needs an rng"
        trails = np.unique(source.segments.trail[nearby])
        count = max(1, int(round(keep_fraction * len(trails))))
        kept = rng.choice(trails, size=count, replace=False)
        nearby = nearby[np.isin(source.segments.trail[nearby], kept)]
    if active:
        assert rng is not None, "randomising trails needs an rng"
        return randomise_segments(source.segments, source.vertices(), nearby, rng, randomise,
                                  lefthand=source.lefthand)
    return source.segments.take(nearby)


def render_sample(source: PreparedTrails, tile: Tile, *, grid: GridSpec, targets: TargetSettings,
                  keep_fraction: float | None = None, rng: np.random.Generator | None = None,
                  randomise: TrailRandomisation | None = None, window: RecordingWindow | None = None,
                  meta: dict[str, Any] | None = None, segments: Segments | None = None) -> dict[str, Any]:
    """The sample dict of one tile (module docstring), drawn from ``tile_segments`` (the arguments up to
    ``window`` are its), or from ``segments`` when given (already drawn, with the same arguments)."""
    if segments is None:
        segments = tile_segments(source, tile, keep_fraction=keep_fraction, rng=rng, randomise=randomise,
                                 window=window)
    raster, mask = rasterise_with_mask(segments, tile, **asdict(RasterSettings.of_grid(grid)))
    points, points_norm, truncated = _targets(source, tile, targets, grid.num_points)
    if (keep_fraction is not None or (window is not None and window.active)) \
            and targets.min_kept_support_fraction is not None and len(points):
        supported = mask_support(points, mask, tile) >= targets.min_kept_support_fraction
        points, points_norm = points[supported], points_norm[supported]
    return {
        "grid": torch.from_numpy(raster),
        "mask": torch.from_numpy(mask),
        "tile_pose": torch.tensor([tile.cx, tile.cy, tile.theta], dtype=torch.float64),
        "gt_points": torch.from_numpy(points),
        "gt_points_norm": torch.from_numpy(points_norm),
        "gt_truncated": truncated,
        "meta": {"dataset": source.name, "lefthand": source.lefthand, **(meta or {})},
    }


def mask_support(lines: np.ndarray, mask: np.ndarray, tile: Tile, step_m: float | None = None) -> np.ndarray:
    """(N,) share of each (N, m, 2) tile-metre line's length whose points fall in a mask cell.

    Lines are sampled every ``step_m`` (default half a cell) along their arc length; row 0 of ``mask`` is
    the lowest y, as in ``raster``.
    """
    from trailtr_pl.geometry import sample_polylines

    step = tile.resolution_m / 2 if step_m is None else step_m
    samples = sample_polylines(list(lines), step)
    height, width = mask.shape
    col = np.floor((samples.xy[:, 0] + tile.width_m / 2) / tile.resolution_m).astype(np.int64)
    row = np.floor((samples.xy[:, 1] + tile.height_m / 2) / tile.resolution_m).astype(np.int64)
    inside = (col >= 0) & (col < width) & (row >= 0) & (row < height)
    hit = np.zeros(len(col), dtype=bool)
    hit[inside] = mask[row[inside], col[inside]]
    total = np.bincount(samples.owner, weights=samples.weight, minlength=len(lines))
    covered = np.bincount(samples.owner, weights=samples.weight * hit, minlength=len(lines))
    return covered / np.maximum(total, 1e-12)


def _targets(source: PreparedTrails, tile: Tile, targets: TargetSettings,
             num_points: int) -> tuple[np.ndarray, np.ndarray, bool]:
    if source.graph is None:
        empty = np.zeros((0, num_points, 2), dtype=np.float32)
        return empty, empty.copy(), False
    from trailtr_pl.data.targets import tile_targets

    gt = tile_targets(source.graph, tile, num_points=num_points, max_paths=targets.max_paths)
    return (np.ascontiguousarray(gt.points, dtype=np.float32), np.ascontiguousarray(gt.points_norm, dtype=np.float32),
            bool(gt.truncated))


ROTATION_SEED = 20250611  # of the rotated evaluation tiles; a constant, so every run sees the same ones


class GridTileDataset(Dataset):
    """The fixed tiling of every dataset, concatenated in order; index -> tile is deterministic.

    ``rotate``: each tile keeps its centre but turns by its own angle, uniform in [-pi, pi) and fixed by
    its index alone (not by ``seed``, so runs of different seeds see the same tiles): validation tiles
    that are not aligned with the map's axes (the augmentation ablation asks how a model trained on
    axis-aligned tiles fares on those).
    """

    def __init__(self, sources: Sequence[PreparedTrails], *, grid: GridSpec, targets: TargetSettings = TargetSettings(),
                 stride_m: float | tuple[float, float] | None = None, stride_fraction: float = 1.0,
                 rotate: bool = False, seed: int = 0) -> None:
        self.sources = list(sources)
        self.grid, self.targets, self.seed = grid, targets, seed
        self.tiles: list[tuple[int, Tile]] = []
        for k, source in enumerate(self.sources):
            points = source.trail_points
            for tile in grid_tiles(points_bounds(points), width_m=grid.tile_width_m, height_m=grid.tile_height_m,
                                   resolution_m=grid.resolution_m, stride_m=stride_m,
                                   stride_fraction=stride_fraction, occupied=points):
                self.tiles.append((k, tile))
        if rotate:
            self.tiles = [(k, replace(tile, theta=float(np.random.default_rng(sample_seed(ROTATION_SEED, index)).uniform(
                -np.pi, np.pi)))) for index, (k, tile) in enumerate(self.tiles)]

    def __len__(self) -> int:
        return len(self.tiles)

    def __getitem__(self, index: int) -> dict[str, Any]:
        source_index, tile = self.tiles[index]
        # Nothing here is random; the seed is recorded so every sample carries one, as in training.
        meta = {"tile_index": int(index), "seed": sample_seed(self.seed, index), "epoch": -1}
        return render_sample(self.sources[source_index], tile, grid=self.grid, targets=self.targets, meta=meta)


class RandomTileDataset(Dataset):
    """Augmented training tiles: random dataset (by weight), centre, rotation and subset of trails.

    ``keep_scale``: the keep fraction is uniform in ``keep_fraction`` (``"uniform"``) or log-uniform
    (``"log"``, many sparse tiles); ``randomise``: per-trail perturbations of the kept trails (off: None
    or all zero). With both at their defaults the samples are those of the dataset without them.

    Indices ``>= tiles_per_epoch`` address later epochs (``EpochSampler`` yields ``epoch * n + i``), so
    worker processes that persist across epochs need no epoch update; ``set_epoch`` shifts plain
    ``0 .. n-1`` indexing instead.
    """

    def __init__(self, sources: Sequence[PreparedTrails], *, grid: GridSpec, tiles_per_epoch: int,
                 weights: Sequence[float] | None = None, targets: TargetSettings = TargetSettings(),
                 keep_fraction: tuple[float, float] = (0.3, 1.0), keep_scale: str = "uniform",
                 randomise: TrailRandomisation | None = None, window: RecordingWindow | None = None,
                 rotate: bool = True, seed: int = 0) -> None:
        if not sources:
            raise ValueError("RandomTileDataset needs at least one dataset")
        self.sources = list(sources)
        weights = np.ones(len(self.sources)) if weights is None else np.asarray(weights, dtype=np.float64)
        if weights.shape != (len(self.sources),) or np.any(weights < 0) or weights.sum() <= 0:
            raise ValueError(f"weights must be {len(self.sources)} non-negative numbers, got {weights.tolist()}")
        lo, hi = keep_fraction
        if not 0 < lo <= hi <= 1:
            raise ValueError(f"keep_fraction must satisfy 0 < min <= max <= 1, got {keep_fraction}")
        if keep_scale not in KEEP_SCALES:
            raise ValueError(f"keep_scale must be one of {KEEP_SCALES}, got {keep_scale!r}")
        self.keep_scale = keep_scale
        self.randomise = randomise if randomise is not None and randomise.active else None
        if self.randomise is not None:
            for source in sources:
                source.vertices()  # once here, not in every loader worker
        self.window = window if window is not None and window.active else None
        self.weights = weights / weights.sum()
        self.tiles_per_epoch = int(tiles_per_epoch)
        self.grid, self.targets = grid, targets
        self.keep_fraction, self.rotate, self.seed = (float(lo), float(hi)), rotate, seed
        self.epoch = 0

    def set_epoch(self, epoch: int) -> None:
        self.epoch = int(epoch)

    def __len__(self) -> int:
        return self.tiles_per_epoch

    def __getitem__(self, index: int) -> dict[str, Any]:
        return self.draw(index).sample

    def draw(self, index: int) -> TrainingTile:
        """Sample ``index`` with what it was drawn from: its dataset, tile and segments."""
        epoch, item = divmod(int(index), self.tiles_per_epoch)
        epoch += self.epoch
        seed = sample_seed(self.seed, epoch, item)
        rng = np.random.default_rng(seed)
        source_index = int(rng.choice(len(self.sources), p=self.weights))
        source = self.sources[source_index]
        tile = sample_tile(rng, area=source.area, width_m=self.grid.tile_width_m, height_m=self.grid.tile_height_m,
                           resolution_m=self.grid.resolution_m, rotate=self.rotate)
        keep = sample_keep_fraction(rng, *self.keep_fraction, scale=self.keep_scale)
        segments = tile_segments(source, tile, keep_fraction=keep, rng=rng, randomise=self.randomise,
                                 window=self.window)
        meta = {"tile_index": item, "seed": seed, "epoch": epoch}
        sample = render_sample(source, tile, grid=self.grid, targets=self.targets, keep_fraction=keep,
                               window=self.window, meta=meta, segments=segments)
        return TrainingTile(source_index, tile, segments, sample)


@dataclass(frozen=True)
class TrainingTile:
    """One augmented training sample and what it was drawn from (``RandomTileDataset.draw``)."""

    source_index: int
    tile: Tile
    segments: Segments  # the kept (and perturbed) segments the sample's grid rasterises, world frame
    sample: dict[str, Any]
