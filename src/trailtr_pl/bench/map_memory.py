"""Peak memory of map inference against area: ``python -m trailtr_pl.bench map_memory [--sizes 4,8,16]``.

For each size n it writes a synthetic n x n block town (``road_grid_dataset``, 80 m blocks, trails in
proportion to the area, so the trail table grows like the area), then builds its map with the rule-based
baseline in a fresh process, twice: streamed as ``predict`` does it (trails bucketed per block on disk,
``trail_chunk_rows`` rows at a time) and with the whole table in memory (``read_dataset`` +
``prepare_trails``, the way the map was built before streaming). It prints each run's peak resident
memory (``ru_maxrss``, which includes the ~0.4 GB of the imported libraries) and the growth over the
smallest area.
"""

from __future__ import annotations

import argparse
import multiprocessing
import resource
import tempfile
import time
from pathlib import Path

import numpy as np


def _build(mode: str, folder: str, out: str, chunk_rows: int, block_m: float, queue) -> None:
    from trailtr_pl.data.dataset import prepare_trails
    from trailtr_pl.format import read_dataset
    from trailtr_pl.grid import PAPER_GRID
    from trailtr_pl.mapping.inference import BlockedTilePredictor, TilePredictor
    from trailtr_pl.mapping.pipeline import MapSettings, build_map, plan_hashes
    from trailtr_pl.mapping.tiling import MapTiling
    from trailtr_pl.mapping.trail_blocks import bucket_segments
    from trailtr_pl.model.rule_based import RuleBasedExtractor

    grid = PAPER_GRID  # the paper's grid (sigma 2 cells, as conf/train.yaml)
    settings = MapSettings(grid=grid, tiling=MapTiling.of_grid(grid, block_m=block_m))
    net = RuleBasedExtractor(grid=grid)
    baseline = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    started = time.perf_counter()
    if mode == "streamed":
        blocks = bucket_segments(Path(folder) / "trails.parquet", Path(out) / "segments",
                                 block_m=settings.tiling.block_m, rows_per_chunk=chunk_rows, progress=False)
        predictor = BlockedTilePredictor(net=net, blocks=blocks, tiling=settings.tiling, grid=grid)
        hashes = blocks.tile_hashes(settings.tiling)
    else:
        dataset = read_dataset(folder)
        dataset.lanes = None
        prepared = prepare_trails(dataset)
        predictor = TilePredictor(net=net, segments=prepared.segments, index=prepared.index, grid=grid)
        hashes = plan_hashes(prepared.segments, prepared.index, settings.tiling)
    summary = build_map(hashes=hashes, predictor=predictor, settings=settings, out_dir=Path(out) / "map",
                        model_id="rule_based", progress=False)
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    queue.put((baseline / 1024, peak_kib / 1024, time.perf_counter() - started, summary))


def main(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench map_memory")
    parser.add_argument("--sizes", default="4,8,16", help="town sizes in blocks per side")
    parser.add_argument("--trails-per-block", type=int, default=20)
    parser.add_argument("--chunk-rows", type=int, default=50_000)
    parser.add_argument("--block-m", type=float, default=60.0,
                        help="stitching/bucketing block; a neighbourhood is 3 x 3 blocks, so towns several "
                             "neighbourhoods wide show whether memory follows the area")
    args = parser.parse_args(argv)
    from trailtr_pl.format import write_dataset
    from trailtr_pl.synthetic import road_grid_dataset

    context = multiprocessing.get_context("spawn")
    first: dict[str, float] = {}
    print(f"{'blocks':>6} {'km2':>6} {'rows':>9} {'tiles':>6} {'mode':>9} {'peak MB':>8} {'growth MB':>9} {'s':>6}")
    for size in (int(v) for v in args.sizes.split(",")):
        with tempfile.TemporaryDirectory() as tmp:
            meta, trails, _ = road_grid_dataset(np.random.default_rng(0), blocks=size,
                                                trails=args.trails_per_block * size * size)
            rows = len(trails)
            folder = write_dataset(Path(tmp) / "town", meta, trails)
            del trails
            for mode in ("streamed", "in_memory"):
                queue = context.Queue()
                child = context.Process(target=_build, args=(mode, str(folder), f"{tmp}/{mode}", args.chunk_rows,
                                                             args.block_m, queue))
                child.start()
                _, peak, seconds, summary = queue.get()
                child.join()
                first.setdefault(mode, peak)
                print(f"{size:>6} {(size * 0.08) ** 2:>6.2f} {rows:>9} {summary['tiles']:>6} {mode:>9} "
                      f"{peak:>8.0f} {peak - first[mode]:>9.0f} {seconds:>6.1f}", flush=True)
