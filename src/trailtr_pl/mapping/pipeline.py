"""Trails of one area -> map folder (see ``store``): inference, block stitching, lane graph, updates, merge.

Streaming: the trails themselves never sit in memory whole: ``predict`` first buckets the area's
segments by block on disk (``trail_blocks``) and each tile reads its block's neighbourhood. Then three
passes, each holding a bounded amount of data. (1) Inference, block by block in row
order: the block's tiles are predicted (or reused) and written to ``predictions/<block>.npz``. (2)
Stitching, block by block: the predictions of the block's 3 x 3 neighbourhood are read back (a cache
keeps only the last two block rows), stitched, clipped to the block, optionally checked against the
trail segments around the block (the trail-support filter of ``stitch``) and written to ``pieces/``.
A segment that can support a block's piece lies in a tile overlapping the block, so the update rule below
still re-stitches every block whose pieces it could change. (3) The
lane graph over all pieces needs only their endpoints to link them. Memory therefore grows with a block
row of predictions plus the output lanes and one hash per tile, not with the area's trails or
predictions.

Updates (``previous``): tiles whose content hash (trail segments reaching the tile) matches the previous
map reuse its stored predictions; the others are inferred. Only blocks that one of the changed tiles
overlaps are stitched again; every other block's pieces are copied, so their lanes come out bit for bit
as before unless they share a graph node with a re-stitched block. A previous map of the same model,
grid and tiling but other stitch settings (score threshold, trail-support filter, fusion tolerances)
keeps its predictions and has every block stitched again: trying a map setting costs a stitch, not an
inference.

Regions (``region=(k, n)``): the process owns the k-th range of block columns, infers its tiles plus the
halo tiles of neighbouring blocks that overlap its blocks, and stitches its blocks; ``merge_regions``
joins region folders into one map (copying pieces, rebuilding the graph).
"""

from __future__ import annotations

import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from trailtr_pl.atomic import atomic_directory
from trailtr_pl.data.raster import Segments
from trailtr_pl.data.tiles import Tile
from trailtr_pl.format import Lane, validate_lanes
from trailtr_pl.format.lanes import encode_lanes
from trailtr_pl.geometry import polyline_length
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping.lane_graph import GraphSettings, build_lane_graph
from trailtr_pl.mapping.stitch import StitchSettings, stitch_block
from trailtr_pl.mapping.store import (
    MAP_FORMAT,
    TilePrediction,
    block_name,
    check_map_target,
    load_pieces,
    load_predictions,
    read_tiles_json,
    save_pieces,
    save_predictions,
    write_json,
)
from trailtr_pl.mapping.tiling import (
    HASH_PAD_M,
    Block,
    MapTiling,
    block_inputs,
    lattice_keys,
    region_blocks,
    tile_content_hash,
    tiles_by_block,
)

Predictor = Callable[[Sequence[Tile]], list[TilePrediction]]
SegmentsOfBlock = Callable[[Block], tuple[np.ndarray, np.ndarray]]
FORMAT = MAP_FORMAT


@dataclass(frozen=True)
class MapSettings:
    """Everything the map pipeline is configured with: the network's ``grid`` (trail grid, tile size and
    points per line), how the area is tiled, stitched and linked, and the inference batch size."""

    grid: GridSpec
    tiling: MapTiling
    stitch: StitchSettings = field(default_factory=StitchSettings)
    graph: GraphSettings = field(default_factory=GraphSettings)
    batch_size: int = 8

    def __post_init__(self) -> None:
        size = (self.tiling.width_m, self.tiling.height_m, self.tiling.resolution_m)
        if size != (self.grid.tile_width_m, self.grid.tile_height_m, self.grid.resolution_m):
            raise ValueError(f"the map tiling's tiles {size} are not the grid's "
                             f"{(self.grid.tile_width_m, self.grid.tile_height_m, self.grid.resolution_m)}")

    @property
    def num_points(self) -> int:
        return self.grid.num_points

    def fingerprint(self, model_id: str) -> dict[str, Any]:
        """What stored predictions and pieces depend on; a previous map with another one is not reused.
        The grid is part of it: another sigma or bin count renders other grids, so other lines."""
        return {"format": FORMAT, "model": model_id, "grid": self.grid.to_dict(), "tiling": asdict(self.tiling),
                "stitch": asdict(self.stitch), "num_points": self.num_points}


def _inference_fingerprint(fingerprint: Any) -> Any:
    """The part of a map fingerprint that its stored tile predictions depend on: all but the stitching."""
    if not isinstance(fingerprint, dict):
        return fingerprint
    return {key: value for key, value in fingerprint.items() if key != "stitch"}


def plan_hashes(segments: Segments, index: Any, tiling: MapTiling) -> dict[str, str]:
    """Content hash of every lattice tile that holds a moving trail segment end."""
    keys = lattice_keys(np.vstack([segments.start, segments.end]), tiling)
    out = {}
    for key in keys:
        tile = tiling.tile(key)
        out[key] = tile_content_hash(segments.take(index.query(tile, pad_m=HASH_PAD_M)), tile)
    return out


def build_map(*, hashes: dict[str, str], predictor: Predictor, settings: MapSettings, out_dir: str | Path,
              model_id: str, previous: str | Path | None = None, region: tuple[int, int] = (0, 1),
              progress: bool = True, render: Callable[[list[Lane], Path], None] | None = None,
              block_segments: SegmentsOfBlock | None = None) -> dict[str, Any]:
    """Write the map folder ``out_dir`` (atomically) and return its summary.

    Args:
        hashes: tile key -> content hash (``plan_hashes``), every tile of the area.
        predictor: tiles -> world-frame predictions.
        settings: tiling, stitching and graph settings.
        model_id: identifies the network and its grid settings (part of the fingerprint).
        previous: an earlier map folder of the same area to update.
        region: (k, n) to build only region k of n (see the module docstring).
        render: optional ``render(lanes, png_path)``.
        block_segments: block -> the moving trail segments ((S, 2) starts, (S, 2) ends) that can reach it;
            needed by the stitch settings' trail-support filter (``min_support_fraction``).
    """
    # Before any tile is inferred: the stitch pass would only find out after the whole inference.
    if settings.stitch.min_support_fraction is not None and block_segments is None:
        raise ValueError("the stitch settings filter pieces by trail support: build_map needs block_segments")
    started = time.perf_counter()
    tiling, out_dir = settings.tiling, check_map_target(out_dir)
    fingerprint = settings.fingerprint(model_id)
    by_block = tiles_by_block(hashes, tiling)
    own = region_blocks(list(by_block), *region) if region[1] > 1 else list(by_block)
    old = read_tiles_json(Path(previous)) if previous is not None else None
    restitch_all = False
    if old is not None and old.get("settings") != fingerprint:
        if _inference_fingerprint(old.get("settings")) == _inference_fingerprint(fingerprint):
            print(f"[map] {previous}: other stitch settings, same model, grid and tiling; reusing its tile "
                  f"predictions and stitching every block again")
            restitch_all = True
        else:
            print(f"[map] {previous}: other settings or model; rebuilding everything")
            old = None
    old_hashes: dict[str, str] = old["tiles"] if old else {}
    needed = sorted({k for b in own for k in block_inputs(b, by_block, tiling)} | {k for b in own for k in by_block[b]})
    changed = {k for k in needed if old_hashes.get(k) != hashes[k]}
    removed = [k for k in old_hashes if k not in hashes]
    old_blocks = {tuple(b) for b in old["blocks"]} if old else set()

    with atomic_directory(out_dir, replace=True) as staging:
        previous = Path(previous) if old is not None else None
        infer_s, inferred = _inference_pass(needed, changed, by_block, predictor, settings, previous, staging,
                                            progress)
        dirty = [b for b in own if restitch_all or b not in old_blocks
                 or any(k in changed for k in block_inputs(b, by_block, tiling))
                 or any(tiling.tile_touches_block(tiling.tile(k), b) for k in removed)]
        stitch_started = time.perf_counter()
        _stitch_pass(own, set(dirty), by_block, settings, previous, staging, block_segments)
        stitch_s = time.perf_counter() - stitch_started
        lanes = _write_graph(own, settings, staging)
        write_json(staging / "tiles.json", {"settings": fingerprint, "region": list(region),
                                            "blocks": [list(b) for b in own],
                                            "tiles": {k: hashes[k] for b in own for k in by_block[b]}})
        if render is not None:
            render(lanes, staging / "map.png")
        summary = _summary(lanes, settings, tiles=sum(len(by_block[b]) for b in own), inferred=inferred,
                           blocks=len(own), restitched=len(dirty), infer_s=infer_s, stitch_s=stitch_s,
                           total_s=time.perf_counter() - started)
        write_json(staging / "summary.json", summary)
    return summary


def _inference_pass(needed: list[str], changed: set[str], by_block: dict[Block, list[str]], predictor: Predictor,
                    settings: MapSettings, previous: Path | None, staging: Path,
                    progress: bool) -> tuple[float, int]:
    """Predict (or reuse) every needed tile, writing one predictions file per home block."""
    from tqdm import tqdm

    tiling = settings.tiling
    needed_set = set(needed)
    started = time.perf_counter()
    bar = tqdm(total=len(changed), desc="tiles", unit="tile", disable=not progress)
    for block, keys in by_block.items():
        keys = [k for k in keys if k in needed_set]
        if not keys:
            continue
        reused = load_predictions(previous / "predictions" / f"{block_name(block)}.npz") if previous else {}
        predictions = {k: reused[k] for k in keys if k not in changed and k in reused}
        todo = [k for k in keys if k not in predictions]
        for start in range(0, len(todo), settings.batch_size):
            batch = todo[start:start + settings.batch_size]
            for key, pred in zip(batch, predictor([tiling.tile(k) for k in batch]), strict=True):
                predictions[key] = pred
            bar.update(len(batch))
        save_predictions(staging / "predictions" / f"{block_name(block)}.npz", predictions, settings.num_points)
    bar.close()
    return time.perf_counter() - started, len(changed)


def _stitch_pass(own: list[Block], dirty: set[Block], by_block: dict[Block, list[str]], settings: MapSettings,
                 previous: Path | None, staging: Path, block_segments: SegmentsOfBlock | None = None) -> None:
    cache: dict[Block, dict[str, TilePrediction]] = {}
    for block in own:
        target = staging / "pieces" / f"{block_name(block)}.npz"
        if block not in dirty and previous is not None:
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(previous / "pieces" / target.name, target)
            continue
        for stale in [b for b in cache if b[1] < block[1] - 1]:
            del cache[stale]
        lines, scores = [], []
        for key in block_inputs(block, by_block, settings.tiling):
            home = settings.tiling.block_of(settings.tiling.tile(key))
            if home not in cache:
                cache[home] = load_predictions(staging / "predictions" / f"{block_name(home)}.npz")
            tile_lines, tile_scores = cache[home][key]
            lines += list(tile_lines)
            scores += list(tile_scores)
        segments = block_segments(block) if settings.stitch.min_support_fraction is not None else None
        pieces = stitch_block(lines, scores, bounds=settings.tiling.block_bounds(block), settings=settings.stitch,
                              segments=segments)
        save_pieces(target, pieces)


def _write_graph(blocks: Sequence[Block], settings: MapSettings, folder: Path) -> list[Lane]:
    pieces, ids = [], []
    for block in blocks:
        for k, piece in enumerate(load_pieces(folder / "pieces" / f"{block_name(block)}.npz")):
            pieces.append(piece)
            ids.append(f"b{block_name(block)}_{k}")
    lanes = build_lane_graph(pieces, ids, settings=settings.graph)
    validate_lanes(lanes, str(folder / "lanes.geojson"))
    (folder / "lanes.geojson").write_bytes(encode_lanes(lanes))
    return lanes


def _summary(lanes: list[Lane], settings: MapSettings, *, tiles: int, inferred: int, blocks: int, restitched: int,
             infer_s: float, stitch_s: float, total_s: float) -> dict[str, Any]:
    area = tiles * settings.tiling.tile_area_km2()
    return {"tiles": tiles, "tiles_inferred": inferred, "blocks": blocks, "blocks_restitched": restitched,
            "lanes": len(lanes), "connectors": sum(lane.kind == "connector" for lane in lanes),
            "links": sum(len(lane.successors) for lane in lanes),
            "lane_km": round(sum(polyline_length(lane.points) for lane in lanes) / 1000, 4),
            "area_km2": round(area, 5), "infer_s": round(infer_s, 3), "stitch_s": round(stitch_s, 3),
            "total_s": round(total_s, 3)}


def merge_regions(region_dirs: Sequence[str | Path], out_dir: str | Path, *, settings: MapSettings,
                  render: Callable[[list[Lane], Path], None] | None = None) -> dict[str, Any]:
    """Join the folders of ``build_map(region=(k, n))`` runs into one map folder (atomically)."""
    started = time.perf_counter()
    metas = [(Path(d), read_tiles_json(Path(d))) for d in region_dirs]
    if any(meta is None for _, meta in metas):
        raise FileNotFoundError(f"not every region folder holds tiles.json: {list(region_dirs)}")
    fingerprints = {str(meta["settings"]) for _, meta in metas}
    if len(fingerprints) != 1:
        raise ValueError("region folders were built with different settings or models")
    out_dir = check_map_target(out_dir, inputs=region_dirs)
    with atomic_directory(out_dir, replace=True) as staging:
        blocks: list[Block] = []
        tiles: dict[str, str] = {}
        for folder, meta in metas:
            for bx, by in meta["blocks"]:
                name = f"{block_name((bx, by))}.npz"
                for sub in ("pieces", "predictions"):
                    (staging / sub).mkdir(exist_ok=True)
                    shutil.copyfile(folder / sub / name, staging / sub / name)
                blocks.append((bx, by))
            tiles.update(meta["tiles"])
        blocks.sort(key=lambda b: (b[1], b[0]))
        lanes = _write_graph(blocks, settings, staging)
        write_json(staging / "tiles.json", {"settings": metas[0][1]["settings"], "region": [0, 1],
                                            "blocks": [list(b) for b in blocks], "tiles": tiles})
        if render is not None:
            render(lanes, staging / "map.png")
        summary = _summary(lanes, settings, tiles=len(tiles), inferred=0, blocks=len(blocks), restitched=0,
                           infer_s=0.0, stitch_s=0.0, total_s=time.perf_counter() - started)
        write_json(staging / "summary.json", summary)
    return summary
