"""An area's moving trail segments, bucketed by map block on disk, so no step holds the whole area.

``bucket_segments`` streams trails.parquet once (``iter_trails``: chunks of whole trails), turns each
chunk into moving segments exactly as ``prepare_trails`` does for a whole table, and appends every
segment to the part file of the block holding its start point. A segment keeps its position in the
table (``order``), so a neighbourhood read back from several blocks comes out in table order: the
rasteriser then sums the same segments in the same order as with the whole table in memory, and the
map is bit for bit the same.

``TrailBlocks.neighbourhood(block)`` returns the segments that can reach any tile whose centre lies in
``block``: those starting within ``radius`` blocks of it, where the radius covers half a tile, the
longest segment, the widest footprint and the content-hash pad. A small cache keeps the last two
neighbourhoods: each pass visits blocks in order and asks for one block's several times in a row.
"""

from __future__ import annotations

import json
import math
import sys
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from trailtr_pl.data.raster import Segments, segments_from_trails
from trailtr_pl.data.segment_index import SegmentIndex
from trailtr_pl.format import derive_motion, iter_trails, thin_trails
from trailtr_pl.mapping.tiling import (
    HASH_PAD_M,
    Block,
    MapTiling,
    lattice_keys,
    tile_content_hash,
    tiles_by_block,
)

_FIELDS = ("start", "end", "yaw", "speed", "width", "order")


@dataclass
class TrailDensity:
    """Histogram of segment start points for the map PNG, accumulated chunk by chunk.

    Cells start at ``cell_m``; whenever more than ``max_cells`` are occupied the cell side doubles (the
    counts are re-binned), so memory stays bounded for any area. The PNG has at most a few thousand
    pixels a side anyway.
    """

    cell_m: float = 5.0
    max_cells: int = 2_000_000
    cells: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))  # (K, 2) cell indices
    counts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))  # (K,)

    def add(self, xy: np.ndarray) -> None:
        cells = np.floor(np.asarray(xy, dtype=np.float64).reshape(-1, 2) / self.cell_m).astype(np.int64)
        self._merge(np.concatenate([self.cells, cells]), np.r_[self.counts, np.ones(len(cells), dtype=np.int64)])
        while len(self.cells) > self.max_cells:
            self.cell_m *= 2
            self._merge(np.floor_divide(self.cells, 2), self.counts)

    def _merge(self, cells: np.ndarray, counts: np.ndarray) -> None:
        self.cells, inverse = np.unique(cells.reshape(-1, 2), axis=0, return_inverse=True)
        self.counts = np.bincount(inverse.reshape(-1), weights=counts, minlength=len(self.cells)).astype(np.int64)

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """(K, 2) cell centres and (K,) counts, to draw as a weighted histogram."""
        return (self.cells + 0.5) * self.cell_m, self.counts.astype(np.float64)


@dataclass
class TrailBlocks:
    """Segment part files per block under ``folder`` (see the module docstring)."""

    folder: Path
    block_m: float
    parts: dict[Block, list[Path]]
    max_length_m: float
    max_width_m: float
    segments: int
    density: TrailDensity
    cache_size: int = 2
    _cache: OrderedDict = field(default_factory=OrderedDict, repr=False)

    def save(self) -> Path:
        """Write ``manifest.json`` (and the density) so other processes can ``open`` the folder."""
        np.savez(self.folder / "density.npz", cells=self.density.cells, counts=self.density.counts,
                 cell_m=self.density.cell_m)
        manifest = {"block_m": self.block_m, "max_length_m": self.max_length_m, "max_width_m": self.max_width_m,
                    "segments": self.segments,
                    "parts": [[bx, by, [str(p.relative_to(self.folder)) for p in paths]]
                              for (bx, by), paths in self.parts.items()]}
        temporary = self.folder / "manifest.json.tmp"
        temporary.write_text(json.dumps(manifest))
        temporary.replace(self.folder / "manifest.json")
        return self.folder / "manifest.json"

    @classmethod
    def open(cls, folder: str | Path) -> TrailBlocks:
        """The store ``save`` wrote under ``folder``."""
        folder = Path(folder)
        manifest = json.loads((folder / "manifest.json").read_text())
        with np.load(folder / "density.npz") as stored:
            density = TrailDensity(cell_m=float(stored["cell_m"]), cells=stored["cells"], counts=stored["counts"])
        parts = {(int(bx), int(by)): [folder / p for p in paths] for bx, by, paths in manifest["parts"]}
        return cls(folder=folder, block_m=float(manifest["block_m"]), parts=parts,
                   max_length_m=float(manifest["max_length_m"]), max_width_m=float(manifest["max_width_m"]),
                   segments=int(manifest["segments"]), density=density)

    def radius(self, tiling: MapTiling) -> int:
        """Blocks around a tile's home block that can hold the start of a segment reaching the tile."""
        reach = max(tiling.width_m, tiling.height_m) / 2 + self.max_length_m + self.max_width_m / 2 + HASH_PAD_M + 1.0
        return max(1, math.ceil(reach / self.block_m))

    def neighbourhood(self, block: Block, radius: int) -> tuple[Segments, SegmentIndex]:
        """Segments starting within ``radius`` blocks of ``block``, in table order, and their index."""
        key = (block, radius)
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        bx, by = block
        arrays: dict[str, list[np.ndarray]] = {name: [] for name in _FIELDS}
        for ny in range(by - radius, by + radius + 1):
            for nx in range(bx - radius, bx + radius + 1):
                for part in self.parts.get((nx, ny), []):
                    with np.load(part) as stored:
                        for name in _FIELDS:
                            arrays[name].append(stored[name])
        joined = {name: (np.concatenate(v) if v else np.zeros((0, 2) if name in ("start", "end") else 0))
                  for name, v in arrays.items()}
        order = np.argsort(joined["order"], kind="stable")
        segments = Segments(joined["start"][order].reshape(-1, 2), joined["end"][order].reshape(-1, 2),
                            joined["yaw"][order], joined["speed"][order], joined["width"][order],
                            joined["order"][order].astype(np.int64))
        value = (segments, SegmentIndex(segments))
        self._cache[key] = value
        if len(self._cache) > self.cache_size:
            self._cache.popitem(last=False)
        return value

    def tile_hashes(self, tiling: MapTiling) -> dict[str, str]:
        """Content hash of every lattice tile holding a moving segment end, block by block.

        Equal to ``pipeline.plan_hashes`` over the whole area. The keys come from each block's own
        segments (every point is looked at once); each tile is then hashed from its home block's
        neighbourhood, which holds every segment that can reach it.
        """
        if tiling.block_m != self.block_m:
            raise ValueError(f"segments were bucketed in {self.block_m} m blocks, the tiling uses {tiling.block_m} m")
        keys: set[str] = set()
        for block in self.parts:
            segments, _ = self.neighbourhood(block, 0)
            keys.update(lattice_keys(np.vstack([segments.start, segments.end]), tiling))
        radius = self.radius(tiling)
        hashes: dict[str, str] = {}
        for block, block_keys in tiles_by_block(keys, tiling).items():
            segments, index = self.neighbourhood(block, radius)
            for key in block_keys:
                tile = tiling.tile(key)
                hashes[key] = tile_content_hash(segments.take(index.query(tile, pad_m=HASH_PAD_M)), tile)
        return dict(sorted(hashes.items(), key=lambda kv: tuple(int(v) for v in kv[0].split("_"))[::-1]))


def bucket_segments(trails_path: str | Path, folder: str | Path, *, block_m: float, min_speed_mps: float = 1.0,
                    max_segment_m: float = 50.0, rows_per_chunk: int = 1_000_000,
                    trail_interval_s: float | None = None, progress: bool = True) -> TrailBlocks:
    """Stream ``trails_path`` into per-block segment parts under ``folder`` (created; caller removes it).

    Segments are those of ``prepare_trails``: motion derived per trail, trails thinned to
    ``trail_interval_s`` when given, slower than ``min_speed_mps`` or longer than ``max_segment_m`` dropped.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    parts: dict[Block, list[Path]] = {}
    density = TrailDensity()
    order_offset, rows, max_length, max_width = 0, 0, 0.0, 0.0
    for chunk_number, chunk in enumerate(iter_trails(trails_path, rows_per_chunk=rows_per_chunk)):
        rows += len(chunk)
        moving = derive_motion(chunk)
        if trail_interval_s is not None:  # chunks hold whole trails, so thinning a chunk thins its trails
            moving = thin_trails(moving, trail_interval_s)
        segments, _ = segments_from_trails(moving, min_speed_mps=min_speed_mps, max_length_m=max_segment_m)
        order = order_offset + np.arange(len(segments), dtype=np.int64)
        order_offset += len(segments)
        if progress:
            print(f"[map] bucketing trails: {rows} rows, {order_offset} moving segments", end="\r",
                  file=sys.stderr, flush=True)
        if len(segments) == 0:
            continue
        max_length = max(max_length, float(np.hypot(*(segments.end - segments.start).T).max()))
        max_width = max(max_width, float(segments.width.max()))
        density.add(segments.start)
        cells = np.floor(segments.start / block_m).astype(np.int64)
        blocks, inverse = np.unique(cells, axis=0, return_inverse=True)
        by_block = np.argsort(inverse.reshape(-1), kind="stable")
        splits = np.cumsum(np.bincount(inverse.reshape(-1), minlength=len(blocks)))[:-1]
        for (bx, by), pick in zip(blocks.tolist(), np.split(by_block, splits), strict=True):
            path = folder / f"{bx}_{by}" / f"{chunk_number:06d}.npz"
            path.parent.mkdir(exist_ok=True)
            np.savez(path, start=segments.start[pick], end=segments.end[pick], yaw=segments.yaw[pick],
                     speed=segments.speed[pick], width=segments.width[pick], order=order[pick])
            parts.setdefault((bx, by), []).append(path)
    if progress:
        print(f"[map] bucketing trails: {rows} rows, {order_offset} moving segments in {len(parts)} blocks",
              file=sys.stderr, flush=True)
    if order_offset == 0:
        raise ValueError(f"{trails_path}: no moving trail segments (speed >= {min_speed_mps} m/s)")
    return TrailBlocks(folder=folder, block_m=float(block_m), parts=parts, max_length_m=max_length,
                       max_width_m=max_width, segments=order_offset, density=density)
