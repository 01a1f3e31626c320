"""Ground-truth extraction speed: ``python -m trailtr_pl.bench targets [--blocks 8] [--block-m 40] [--tiles 300]``.

Builds a synthetic Manhattan grid (``trailtr_pl.synthetic.synthetic_city_lanes``: one lane per direction
on every block edge, a connector for every turn and straight crossing at every intersection) and times
``tile_targets`` on random tiles.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from trailtr_pl.data.targets import LaneGraph, tile_targets
from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import PAPER_GRID  # the paper's grid: this benchmark has no config
from trailtr_pl.synthetic import synthetic_city_lanes


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench targets")
    parser.add_argument("--blocks", type=int, default=8)
    parser.add_argument("--tiles", type=int, default=300)
    parser.add_argument("--block-m", type=float, default=40.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    lanes = synthetic_city_lanes(blocks_x=args.blocks, blocks_y=args.blocks, block_m=args.block_m)
    t0 = time.perf_counter()
    graph = LaneGraph(lanes)
    build_s = time.perf_counter() - t0
    rng = np.random.default_rng(args.seed)
    extent = args.blocks * args.block_m
    tiles = [
        Tile.of_grid(PAPER_GRID, float(x), float(y), float(th))
        for x, y, th in zip(
            rng.uniform(0, extent, args.tiles),
            rng.uniform(0, extent, args.tiles),
            rng.uniform(-np.pi, np.pi, args.tiles),
            strict=True,
        )
    ]
    near = [len(graph.lanes_in_box(**_world_box(t))) for t in tiles]
    t0 = time.perf_counter()
    results = [tile_targets(graph, t, num_points=PAPER_GRID.num_points) for t in tiles]
    elapsed = time.perf_counter() - t0
    counts = np.array([len(r.points) for r in results])
    print(f"lanes={len(lanes)} graph_build_ms={build_s * 1e3:.1f}")
    print(
        f"tiles={len(tiles)} lanes_near_tile_median={int(np.median(near))} paths_per_tile_median={int(np.median(counts))} "
        f"paths_per_tile_max={counts.max()} truncated={sum(r.truncated for r in results)}"
    )
    print(f"tile_targets: {len(tiles) / elapsed:.0f} tiles/s ({elapsed / len(tiles) * 1e3:.2f} ms/tile)")


def _world_box(tile: Tile) -> dict[str, float]:
    corners = tile.world_corners()
    return dict(
        xmin=corners[:, 0].min(), ymin=corners[:, 1].min(), xmax=corners[:, 0].max(), ymax=corners[:, 1].max()
    )
