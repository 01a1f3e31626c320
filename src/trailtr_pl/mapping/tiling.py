"""How a map area is cut for inference: a fixed tile lattice, blocks of tiles, regions of blocks.

Tiles sit on a lattice anchored at the frame origin (centre ``(i * stride_x, j * stride_y)``, key
``"i_j"``), not on the data's bounding box, so adding trails at the edge of the area adds tiles without
moving the existing ones (a map update can then compare tiles one by one). Only lattice tiles that hold
a moving trail segment are used.

Blocks: squares of ``block_m`` anchored at the origin. A tile belongs to the block holding its centre;
a block is stitched from every tile that overlaps the block grown by ``margin_m`` (its own and some
of its 8 neighbours', as ``block_m >= width / 2 + margin_m``), so the memory of a stitch is bounded by
a block whatever the area. Regions (for several processes) are contiguous ranges of block columns.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from trailtr_pl.data.raster import Segments
from trailtr_pl.data.tiles import Tile
from trailtr_pl.grid import GridSpec

Block = tuple[int, int]
# Segments passing this close to a tile are part of its content hash (footprint half width plus smoothing).
HASH_PAD_M = 3.0


@dataclass(frozen=True)
class MapTiling:
    width_m: float
    height_m: float
    resolution_m: float
    stride_fraction: float = 0.5
    block_m: float = 240.0
    margin_m: float = 10.0

    @classmethod
    def of_grid(cls, grid: GridSpec, **kwargs: float) -> MapTiling:
        """The lattice of ``grid``'s tiles (``kwargs``: stride_fraction, block_m, margin_m)."""
        return cls(width_m=grid.tile_width_m, height_m=grid.tile_height_m, resolution_m=grid.resolution_m, **kwargs)

    def __post_init__(self) -> None:
        if not 0 < self.stride_fraction <= 1:
            raise ValueError(f"stride_fraction must be in (0, 1], got {self.stride_fraction}")
        if self.block_m < max(self.width_m, self.height_m) / 2 + self.margin_m:
            raise ValueError(f"block_m={self.block_m} must be at least half a tile plus margin_m")

    @property
    def stride(self) -> tuple[float, float]:
        return self.stride_fraction * self.width_m, self.stride_fraction * self.height_m

    def tile(self, key: str) -> Tile:
        i, j = (int(v) for v in key.split("_"))
        sx, sy = self.stride
        return Tile(i * sx, j * sy, 0.0, self.width_m, self.height_m, self.resolution_m)

    def block_of(self, tile: Tile) -> Block:
        return int(np.floor(tile.cx / self.block_m)), int(np.floor(tile.cy / self.block_m))

    def block_bounds(self, block: Block) -> tuple[float, float, float, float]:
        bx, by = block
        return bx * self.block_m, by * self.block_m, (bx + 1) * self.block_m, (by + 1) * self.block_m

    def tile_touches_block(self, tile: Tile, block: Block) -> bool:
        """Whether the tile's rectangle overlaps the block grown by ``margin_m``."""
        xmin, ymin, xmax, ymax = self.block_bounds(block)
        m = self.margin_m
        return (tile.cx - self.width_m / 2 < xmax + m and tile.cx + self.width_m / 2 > xmin - m
                and tile.cy - self.height_m / 2 < ymax + m and tile.cy + self.height_m / 2 > ymin - m)

    def tile_area_km2(self) -> float:
        """Area one tile adds to the covered area (one stride cell)."""
        sx, sy = self.stride
        return sx * sy / 1e6


def _axis_candidates(values: np.ndarray, stride: float, size: float) -> tuple[np.ndarray, np.ndarray]:
    """Lattice indices k whose interval [k*stride - size/2, k*stride + size/2) may hold each value.

    Returns (P, R) int candidates and (P, R) bool "really inside".
    """
    highest = np.floor((values + size / 2) / stride).astype(np.int64)
    candidates = highest[:, None] - np.arange(int(np.ceil(size / stride)) + 1)[None]
    inside = (candidates * stride - size / 2 <= values[:, None]) & (values[:, None] < candidates * stride + size / 2)
    return candidates, inside


def lattice_keys(points: np.ndarray, tiling: MapTiling) -> list[str]:
    """Keys ``"i_j"`` of the lattice tiles holding any of the (P, 2) points, sorted by (j, i)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) == 0:
        return []
    ci, inside_i = _axis_candidates(p[:, 0], tiling.stride[0], tiling.width_m)
    cj, inside_j = _axis_candidates(p[:, 1], tiling.stride[1], tiling.height_m)
    valid = inside_i[:, :, None] & inside_j[:, None, :]  # (P, Ri, Rj)
    i = np.broadcast_to(ci[:, :, None], valid.shape)[valid]
    j = np.broadcast_to(cj[:, None, :], valid.shape)[valid]
    pairs = np.unique(np.stack([j, i], axis=1), axis=0)
    return [f"{ii}_{jj}" for jj, ii in pairs.tolist()]


def tiles_by_block(keys: Iterable[str], tiling: MapTiling) -> dict[Block, list[str]]:
    """Tile keys grouped by home block, blocks in row-major order."""
    groups: dict[Block, list[str]] = {}
    for key in keys:
        groups.setdefault(tiling.block_of(tiling.tile(key)), []).append(key)
    return {block: groups[block] for block in sorted(groups, key=lambda b: (b[1], b[0]))}


def block_inputs(block: Block, keys_by_block: dict[Block, list[str]], tiling: MapTiling) -> list[str]:
    """Keys of the tiles (of this block and its 8 neighbours) that overlap the grown block."""
    bx, by = block
    out = []
    for ny in (by - 1, by, by + 1):
        for nx in (bx - 1, bx, bx + 1):
            out += [k for k in keys_by_block.get((nx, ny), []) if tiling.tile_touches_block(tiling.tile(k), block)]
    return out


def region_blocks(blocks: Sequence[Block], region: int, regions: int) -> list[Block]:
    """Blocks of region ``region`` of ``regions``: contiguous ranges of block columns, about equal in count."""
    if not 0 <= region < regions:
        raise ValueError(f"region {region} is not in 0..{regions - 1}")
    columns = sorted({b[0] for b in blocks})
    counts = np.array([sum(1 for b in blocks if b[0] == c) for c in columns])
    # Cut the cumulative block count into equal shares: column c goes to share floor(cum_before / share).
    before = np.cumsum(counts) - counts
    owner = np.minimum((before * regions) // max(int(counts.sum()), 1), regions - 1)
    mine = {c for c, o in zip(columns, owner, strict=True) if o == region}
    return [b for b in blocks if b[0] in mine]


def tile_content_hash(segments: Segments, tile: Tile, *, pad_m: float = HASH_PAD_M) -> str:
    """SHA-1 of the trail segments that can reach the tile's grid (order-independent).

    A segment counts when it passes within ``pad_m`` of the tile rectangle (footprint half width and
    smoothing reach); its end points, speed and width are hashed, rounded to 0.1 mm, as sorted rows.
    """
    start, end = tile.world_to_tile(segments.start), tile.world_to_tile(segments.end)
    half = np.array([tile.width_m / 2 + pad_m, tile.height_m / 2 + pad_m])
    near = _segments_hit_box(start, end, -half, half)
    rows = np.column_stack([segments.start[near], segments.end[near], segments.speed[near], segments.width[near]])
    rows = np.round(rows, 4) + 0.0  # + 0.0 turns -0.0 into 0.0, so equal values hash equally
    rows = rows[np.lexsort(rows.T[::-1])] if len(rows) else rows
    return hashlib.sha1(np.ascontiguousarray(rows, dtype=np.float64).tobytes()).hexdigest()


def _segments_hit_box(start: np.ndarray, end: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(S,) bool: segments start -> end (S, 2) that meet the closed box [lo, hi] (slab test)."""
    delta = end - start
    t0, t1 = np.zeros(len(start)), np.ones(len(start))
    for axis in range(2):
        d, a = delta[:, axis], start[:, axis]
        with np.errstate(divide="ignore", invalid="ignore"):
            ta, tb = (lo[axis] - a) / d, (hi[axis] - a) / d
        flat = d == 0
        t0 = np.maximum(t0, np.where(flat, -np.inf, np.minimum(ta, tb)))
        t1 = np.minimum(t1, np.where(flat, np.inf, np.maximum(ta, tb)))
        t1 = np.where(flat & ((a < lo[axis]) | (a > hi[axis])), -1.0, t1)
    return t0 <= t1
