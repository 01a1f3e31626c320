"""A bucket index over trail segments: the segments that can touch a tile, quickly (data and map inference)."""

from __future__ import annotations

import numpy as np

from trailtr_pl.data.raster import Segments
from trailtr_pl.data.tiles import Tile


class SegmentIndex:
    """Bucket grid over segment midpoints: the segments that can touch a rotated tile, quickly.

    Segments are sorted by bucket (row-major), so the buckets of one bucket row within a column range
    form one contiguous slice; a query is one slice per bucket row.
    """

    def __init__(self, segments: Segments, bucket_m: float = 20.0) -> None:
        self.bucket_m = bucket_m
        midpoints = (segments.start + segments.end) / 2
        self.origin = midpoints.min(axis=0) if len(segments) else np.zeros(2)
        cells = np.floor((midpoints - self.origin) / bucket_m).astype(np.int64)
        self.nx, self.ny = (cells.max(axis=0) + 1).tolist() if len(segments) else (1, 1)
        key = cells[:, 1] * self.nx + cells[:, 0]
        self.order = np.argsort(key, kind="stable")
        self.starts = np.searchsorted(key[self.order], np.arange(self.nx * self.ny + 1))
        # A segment reaches at most half its length plus half its (footprint) width from its midpoint.
        half_length = np.hypot(*(segments.end - segments.start).T) / 2
        self.reach = float((half_length + segments.width / 2).max(initial=0.0)) + 1.0

    def query(self, tile: Tile, pad_m: float = 0.0) -> np.ndarray:
        """Sorted indices of the segments whose midpoints lie within ``reach + pad_m`` of the tile's bounding box.

        Every segment whose footprint touches the tile is included; with ``pad_m``, also every segment
        passing within ``pad_m`` of it (whatever the widths of the other indexed segments).
        """
        corners = tile.world_corners()
        reach = self.reach + pad_m
        lo = np.floor((corners.min(axis=0) - reach - self.origin) / self.bucket_m).astype(np.int64)
        hi = np.floor((corners.max(axis=0) + reach - self.origin) / self.bucket_m).astype(np.int64)
        x0, x1 = max(lo[0], 0), min(hi[0], self.nx - 1)
        y0, y1 = max(lo[1], 0), min(hi[1], self.ny - 1)
        if x0 > x1 or y0 > y1:
            return np.zeros(0, dtype=np.int64)
        rows = np.arange(y0, y1 + 1) * self.nx
        slices = [self.order[self.starts[r + x0]:self.starts[r + x1 + 1]] for r in rows]
        return np.sort(np.concatenate(slices))
