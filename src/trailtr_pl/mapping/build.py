"""Whole-area maps built with one model: its settings, the folders to write, the build of each.

``predict`` (``python -m trailtr_pl.predict``) and ``real_report`` both build their maps here: a
``MapModel`` (the network, its id, the ``MapSettings`` on its grid), an ``output_plan`` of (dataset
folder, map folder, earlier map) with every target checked, and ``build_maps`` streaming each folder's
trails into per-block segment files and running ``pipeline.build_map`` over them.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from trailtr_pl.atomic import scratch_directory
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping.lane_graph import GraphSettings
from trailtr_pl.mapping.pipeline import MapSettings, build_map
from trailtr_pl.mapping.stitch import StitchSettings
from trailtr_pl.mapping.store import check_map_target, output_names
from trailtr_pl.mapping.tiling import MapTiling


@dataclass(frozen=True)
class MapModel:
    """What every map folder of a run is built with: the network on its device, its id and the settings
    (which hold the network's GridSpec, so the map fingerprint changes with the grid)."""

    net: Any
    model_id: str
    settings: MapSettings
    device: Any
    progress: bool

    @property
    def grid(self) -> GridSpec:
        return self.settings.grid


def settings_on_grid(grid: GridSpec, *, stride_fraction: float, block_m: float, score_threshold: float,
                     batch_size: int, min_support_fraction: float | None = None) -> MapSettings:
    """The map pipeline's settings on ``grid`` from plain values (``predict.map_settings`` reads them from
    its config): tiles at ``stride_fraction`` of the tile size, stitching blocks of ``block_m``, lines
    scoring below ``score_threshold`` left out, lane pieces with trail support on less than
    ``min_support_fraction`` of their length left out (None: no such filter), ``batch_size`` tiles per
    forward pass."""
    tiling = MapTiling.of_grid(grid, stride_fraction=stride_fraction, block_m=block_m)
    stitch = StitchSettings(score_threshold=score_threshold,
                            min_support_fraction=None if min_support_fraction is None else float(min_support_fraction))
    return MapSettings(grid=grid, tiling=tiling, stitch=stitch, graph=GraphSettings(), batch_size=batch_size)


def output_plan(folders: list[Path], *, out: Path, update: Path | None = None,
                subfolders: bool = False) -> list[tuple[Path, Path, Path | None]]:
    """(dataset folder, its map folder, the earlier map of it or None) for each of ``folders``, every map
    folder checked with ``check_map_target``: ``out`` itself for one dataset, ``out/<name>`` for several
    (``subfolders``: for one as for several), the earlier maps under ``update`` alike."""
    from trailtr_pl.format import META_FILE, read_meta

    if len(folders) == 1 and not subfolders:
        targets = [(out, update)]
    else:
        names = output_names([read_meta(Path(f) / META_FILE).name for f in folders], folders)
        targets = [(out / n, update / n if update else None) for n in names]
    plan = []
    for folder, (target, previous) in zip(folders, targets, strict=True):
        check_map_target(target, inputs=folders)
        plan.append((Path(folder), target, previous))
    return plan


def build_maps(model: MapModel, plan: list[tuple[Path, Path, Path | None]], *, trail_chunk_rows: int,
               region: tuple[int, int] = (0, 1)) -> list[dict[str, Any]]:
    """One map per (dataset folder, map folder, earlier map or None) of ``plan`` (``output_plan``), each
    from the folder's trails.parquet streamed in chunks of ``trail_chunk_rows``; returns their summaries."""
    return build_map_variants([(model, plan)], trail_chunk_rows=trail_chunk_rows, region=region)[0]


def build_map_variants(variants: list[tuple[MapModel, list[tuple[Path, Path, Path | None]]]], *,
                       trail_chunk_rows: int, region: tuple[int, int] = (0, 1)) -> list[list[dict[str, Any]]]:
    """``build_maps`` for several (model, plan) pairs over the same dataset folders in the same order,
    e.g. one map re-stitched at several score thresholds: each folder's trails are bucketed once for all
    of them, which needs one block size and one grid trail filter. Returns each variant's summaries."""
    from trailtr_pl.mapping.trail_blocks import bucket_segments

    first = variants[0][0]
    for model, plan in variants:
        if [row[0] for row in plan] != [row[0] for row in variants[0][1]]:
            raise ValueError("build_map_variants: every plan must list the same dataset folders in the same order")
        bucketing = (model.settings.tiling.block_m, model.grid.min_speed_mps, model.grid.trail_interval_s)
        if bucketing != (first.settings.tiling.block_m, first.grid.min_speed_mps, first.grid.trail_interval_s):
            raise ValueError(f"build_map_variants: {model.model_id} buckets trails differently (block_m, "
                             f"min_speed_mps, trail_interval_s = {bucketing}) from {first.model_id}")
    summaries: list[list[dict[str, Any]]] = [[] for _ in variants]
    for index, (folder, _, _) in enumerate(variants[0][1]):
        outs = [plan[index][1] for _, plan in variants]
        for out in outs:
            out.parent.mkdir(parents=True, exist_ok=True)
        # The bucketed segments can be as large as the trails; keep them on the (first) output's disk.
        with scratch_directory(outs[0].parent, f".{outs[0].name}.segments-") as scratch:
            blocks = bucket_segments(Path(folder) / "trails.parquet", scratch, block_m=first.settings.tiling.block_m,
                                     min_speed_mps=first.grid.min_speed_mps,
                                     trail_interval_s=first.grid.trail_interval_s,
                                     rows_per_chunk=trail_chunk_rows, progress=first.progress)
            for (model, plan), done in zip(variants, summaries, strict=True):
                _, out, update = plan[index]
                summary = build_folder(model, blocks, out, update, region)
                print(f"[predict] {out.name}: {json.dumps(summary)} -> {out}")
                done.append(summary)
    return summaries


def density_renderer(blocks: Any) -> Any:
    """``render(lanes, png_path)`` drawing the lanes over the bucketed trails' density."""
    from trailtr_pl.mapping.render import render_map

    centres, counts = blocks.density.points()

    def render(lanes: list, path: Path) -> None:
        render_map(lanes, centres, path, weights=counts, cell_m=blocks.density.cell_m)

    return render


def build_folder(model: MapModel, blocks: Any, out: Path, update: Path | None,
                 region: tuple[int, int]) -> dict[str, Any]:
    """One map (``region`` k/n of it) into ``out`` from the bucketed trails ``blocks``, reusing the tiles of
    the earlier map ``update`` where their inputs are unchanged; returns its summary."""
    from trailtr_pl.mapping.inference import BlockedTilePredictor

    tiling = model.settings.tiling
    predictor = BlockedTilePredictor(net=model.net, blocks=blocks, tiling=tiling, grid=model.grid, device=model.device)
    support = model.settings.stitch
    # A segment that passes within the support radius of a block's pieces starts at most its own length
    # plus that radius outside the block.
    reach_blocks = max(1, math.ceil((blocks.max_length_m + support.support_half_width_m + 1.0) / blocks.block_m))

    def block_segments(block: Any) -> tuple[Any, Any]:
        segments, _ = blocks.neighbourhood(block, reach_blocks)
        return segments.start, segments.end

    return build_map(hashes=blocks.tile_hashes(tiling), predictor=predictor, settings=model.settings, out_dir=out,
                     model_id=model.model_id, previous=update, region=region, progress=model.progress,
                     render=density_renderer(blocks), block_segments=block_segments)
