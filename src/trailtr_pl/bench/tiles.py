"""Tile throughput: ``python -m trailtr_pl.bench tiles [--data DIR] [--tiles N] [--trails N]``.

Renders default tiles (60 m x 30 m at 0.3 m, 6 bins + speed) on one core and prints tiles/s for
augmented training tiles and fixed validation tiles, with and without ground truth, and the ratio to a
per-segment loop rasteriser (``loop_rasterise``: the textbook version, one full-grid test per segment).
Without ``--data`` it uses ``trailtr_pl.synthetic.road_grid_dataset``: a synthetic right-hand road grid
with per-block lanes and vehicles driving random routes through it at 10 Hz.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np
import torch
from scipy.ndimage import gaussian_filter

from trailtr_pl.data.dataset import GridTileDataset, RandomTileDataset, prepare_trails
from trailtr_pl.data.raster import RasterSettings, Segments, rasterise, segment_yaw, yaw_bins
from trailtr_pl.data.tiles import Tile, sample_tile
from trailtr_pl.format import TrailDataset, read_dataset
from trailtr_pl.grid import PAPER_GRID
from trailtr_pl.synthetic import road_grid_dataset


def loop_rasterise(segments: Segments, tile: Tile, *, bins: int, sigma: float, min_speed_mps: float) -> np.ndarray:
    """The straightforward rasteriser: for each segment, test every cell centre of the grid."""
    height, width = tile.shape
    xs = -tile.width_m / 2 + (np.arange(width) + 0.5) * tile.resolution_m
    ys = -tile.height_m / 2 + (np.arange(height) + 0.5) * tile.resolution_m
    cx, cy = np.meshgrid(xs, ys)
    counts = np.zeros((bins, height, width))
    speed_sum = np.zeros((height, width))
    start_t, end_t = tile.world_to_tile(segments.start), tile.world_to_tile(segments.end)
    direction = yaw_bins(segment_yaw(start_t, end_t, tile.world_yaw_to_tile(segments.yaw)), bins)
    for k in range(len(segments)):
        if segments.speed[k] < min_speed_mps:
            continue
        delta = end_t[k] - start_t[k]
        length = np.hypot(*delta)
        if length == 0:
            continue
        u = delta / length
        dx, dy = cx - start_t[k, 0], cy - start_t[k, 1]
        along, across = dx * u[0] + dy * u[1], dy * u[0] - dx * u[1]
        hit = (along >= 0) & (along < length) & (np.abs(across) <= max(segments.width[k], tile.resolution_m) / 2)
        counts[direction[k]] += hit
        speed_sum += hit * segments.speed[k]
    total = gaussian_filter(counts.sum(axis=0), sigma, mode="constant")
    counts = gaussian_filter(counts, (0, sigma, sigma), mode="constant")
    speed = np.divide(gaussian_filter(speed_sum, sigma, mode="constant"), total, out=np.zeros_like(total),
                      where=total > 1e-6)
    return np.concatenate([counts, speed[None]]).astype(np.float32)


def _rate(fn, count: int, repeats: int = 3) -> tuple[float, float]:
    """(tiles/s, ms/tile) of the fastest of ``repeats`` passes over ``count`` calls: on a shared machine
    the fastest pass is the one least disturbed by other processes."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for i in range(count):
            fn(i)
        best = min(best, time.perf_counter() - start)
    return count / best, 1000 * best / count


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench tiles", description=__doc__.split("\n")[0])
    parser.add_argument("--data", type=Path, help="a trail dataset folder (default: synthetic road grid)")
    parser.add_argument("--tiles", type=int, default=200, help="tiles per measurement")
    parser.add_argument("--trails", type=int, default=300, help="synthetic trails")
    parser.add_argument("--sigma", type=float, default=1.0)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)

    if args.data is None:
        meta, trails, lanes = road_grid_dataset(np.random.default_rng(0), trails=args.trails)
        dataset = TrailDataset(Path("."), meta, trails, lanes)
    else:
        dataset = read_dataset(args.data)
    start = time.perf_counter()
    source = prepare_trails(dataset)
    print(f"dataset {dataset.meta.name}: {dataset.trails['trail_id'].nunique()} trails, {len(dataset.trails)} rows, "
          f"{len(source.segments)} moving segments; prepare (segments, index, support filter, lane graph) "
          f"{time.perf_counter() - start:.2f} s")

    grid = PAPER_GRID.replace(sigma=args.sigma)
    bare = replace(source, graph=None)
    train = RandomTileDataset([bare], grid=grid, tiles_per_epoch=args.tiles)
    val = GridTileDataset([bare], grid=grid)
    for label, src in (("raster only", bare), ("raster + GT", source)):
        if src.graph is None and label != "raster only":
            continue
        train.sources, val.sources = [src], [src]
        train_rate, train_ms = _rate(train.__getitem__, args.tiles)
        val_rate, val_ms = _rate(lambda i, grid=val: grid[i % len(grid)], args.tiles)
        print(f"{label:12s} train (augmented): {train_rate:7.1f} tiles/s ({train_ms:.2f} ms/tile)   "
              f"val (grid, {len(val)} tiles): {val_rate:7.1f} tiles/s ({val_ms:.2f} ms/tile)")
    if source.graph is not None:
        from trailtr_pl.data.targets import tile_targets

        tiles = [sample_tile(np.random.default_rng(i), area=source.area, width_m=grid.tile_width_m,
                             height_m=grid.tile_height_m, resolution_m=grid.resolution_m) for i in range(args.tiles)]
        gt_rate, gt_ms = _rate(lambda i: tile_targets(source.graph, tiles[i], num_points=grid.num_points), args.tiles)
        print(f"GT only (targets.tile_targets, random tiles): {gt_rate:7.1f} tiles/s ({gt_ms:.2f} ms/tile)")

    busiest = max(val.tiles, key=lambda entry: len(source.index.query(entry[1])))[1]
    segments = source.segments.take(source.index.query(busiest))
    reps = max(3, args.tiles // 40)
    settings = asdict(RasterSettings.of_grid(grid))
    _, fast_ms = _rate(lambda i: rasterise(segments, busiest, **settings), reps * 5)
    _, loop_ms = _rate(lambda i: loop_rasterise(segments, busiest, bins=grid.bins, sigma=grid.sigma,
                                                min_speed_mps=grid.min_speed_mps), reps, repeats=1)
    print(f"busiest grid tile ({len(segments)} segments): vectorised {fast_ms:.2f} ms, per-segment loop "
          f"{loop_ms:.1f} ms, speed-up x{loop_ms / fast_ms:.0f}")


if __name__ == "__main__":
    import sys

    main(sys.argv[1:])
