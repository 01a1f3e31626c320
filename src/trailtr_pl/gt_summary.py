"""Ground-truth statistics of trail datasets: ``python -m trailtr_pl.gt_summary DIR [--tiles N]``.

For each dataset folder under DIR (``format.find_datasets``): trail coverage of the HD-map lanes, the
lanes kept by the support filter, and the number of GT paths per tile on the fixed evaluation grid
(edge-to-edge, theta = 0, over the kept lanes' bounds). The last block pools all datasets. Tiles without
any GT path are counted too: they show how much of the grid is empty road-free area.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from trailtr_pl.data.support import coverage, filter_supported_lanes
from trailtr_pl.data.targets import LaneGraph, tile_targets
from trailtr_pl.data.tiles import grid_tiles, points_bounds
from trailtr_pl.errors import DatasetConfigError
from trailtr_pl.format import find_datasets, read_dataset
from trailtr_pl.grid import PAPER_GRID, GridSpec

HISTOGRAM_EDGES = (0, 1, 2, 5, 10, 20, 50, 100, 200)


@dataclass(frozen=True)
class DatasetSummary:
    name: str
    lanes_total: int
    lanes_kept: int
    coverage: float  # length-weighted share of all lane length with trail support
    paths_per_tile: np.ndarray  # (T,) int GT paths of each evaluated tile
    truncated_tiles: int
    seconds: float


def summarise_dataset(
    path: str,
    *,
    max_tiles: int | None = None,
    min_support_fraction: float = 0.5,
    yaw_tolerance_deg: float = 30.0,
    max_paths: int = 200,
    grid: GridSpec,
) -> DatasetSummary:
    """Support-filter the lanes of one dataset folder and count GT paths on its tile grid (tiles of ``grid``'s
    size and resolution, paths of ``grid.num_points`` points).

    ``max_tiles`` evaluates an evenly spaced subset of the grid (deterministic) to bound the run time.
    """
    start = time.perf_counter()
    dataset = read_dataset(path, require_lanes=True)
    lanes = dataset.lanes or []
    cov = coverage(lanes, dataset.trails, yaw_tolerance_deg=yaw_tolerance_deg)
    kept = filter_supported_lanes(
        lanes, dataset.trails, min_support_fraction=min_support_fraction, yaw_tolerance_deg=yaw_tolerance_deg
    )
    counts: list[int] = []
    truncated = 0
    if kept:
        graph = LaneGraph(kept)
        tiles = grid_tiles(points_bounds(np.concatenate([lane.points for lane in kept])), width_m=grid.tile_width_m,
                           height_m=grid.tile_height_m, resolution_m=grid.resolution_m)
        if max_tiles is not None and len(tiles) > max_tiles:
            tiles = [tiles[i] for i in np.linspace(0, len(tiles) - 1, max_tiles).round().astype(int)]
        for tile in tiles:
            gt = tile_targets(graph, tile, num_points=grid.num_points, max_paths=max_paths)
            counts.append(len(gt.points))
            truncated += gt.truncated
    return DatasetSummary(
        name=dataset.meta.name,
        lanes_total=len(lanes),
        lanes_kept=len(kept),
        coverage=cov,
        paths_per_tile=np.array(counts, dtype=np.int64),
        truncated_tiles=truncated,
        seconds=time.perf_counter() - start,
    )


def distribution_lines(counts: np.ndarray) -> list[str]:
    """Text lines: min/median/mean/p95/max and a histogram over ``HISTOGRAM_EDGES`` of (T,) counts."""
    if len(counts) == 0:
        return ["  no tiles"]
    stats = (
        f"  paths/tile: min={counts.min()} median={np.median(counts):.1f} mean={counts.mean():.2f} "
        f"p95={np.percentile(counts, 95):.1f} max={counts.max()}"
    )
    edges = np.array([*HISTOGRAM_EDGES, np.iinfo(np.int64).max])
    hist, _ = np.histogram(counts, bins=edges)
    widest = max(hist.max(), 1)
    lines = [stats]
    for lo, hi, n in zip(edges[:-1], edges[1:], hist, strict=True):
        label = f"{lo}" if hi == lo + 1 else (f">={lo}" if hi == edges[-1] else f"{lo}-{hi - 1}")
        lines.append(f"  {label:>8} | {'#' * int(round(40 * n / widest)):<40} {n}")
    return lines


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m trailtr_pl.gt_summary", description=__doc__.splitlines()[0]
    )
    parser.add_argument("path", help="a dataset folder or a folder of them")
    parser.add_argument("--tiles", type=int, default=None, help="evaluate at most N tiles per dataset")
    parser.add_argument("--min-support", type=float, default=0.5)
    parser.add_argument("--yaw-tolerance-deg", type=float, default=30.0)
    parser.add_argument("--max-paths", type=int, default=200)
    args = parser.parse_args(argv)
    from trailtr_pl.cli import exit_on_user_errors

    exit_on_user_errors(summarise_all, args)


def summarise_all(args: argparse.Namespace) -> None:
    """Print the summary of every dataset under ``args.path`` (and the pooled one of several)."""
    if not Path(args.path).is_dir():
        raise DatasetConfigError(f"{args.path}: not a folder (expected a trail dataset folder, or a folder of them)")
    folders = find_datasets(args.path)
    if not folders:
        raise DatasetConfigError(f"{args.path}: no trail dataset (meta.json) under it")
    summaries = []
    for folder in folders:
        s = summarise_dataset(
            str(folder),
            max_tiles=args.tiles,
            min_support_fraction=args.min_support,
            yaw_tolerance_deg=args.yaw_tolerance_deg,
            max_paths=args.max_paths,
            grid=PAPER_GRID,  # the paper's grid: this entry point has no config
        )
        summaries.append(s)
        print(
            f"{s.name}: lanes kept {s.lanes_kept}/{s.lanes_total}, coverage {s.coverage:.3f}, "
            f"tiles {len(s.paths_per_tile)}, truncated {s.truncated_tiles} ({s.seconds:.1f} s)"
        )
        print("\n".join(distribution_lines(s.paths_per_tile)))
    if len(summaries) > 1:
        pooled = np.concatenate([s.paths_per_tile for s in summaries])
        total_length_cov = np.mean([s.coverage for s in summaries])
        print(
            f"all {len(summaries)} datasets: tiles {len(pooled)}, truncated "
            f"{sum(s.truncated_tiles for s in summaries)}, mean coverage {total_length_cov:.3f}"
        )
        print("\n".join(distribution_lines(pooled)))


if __name__ == "__main__":
    main()
