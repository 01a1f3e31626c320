"""One output dataset (a map location) assembled recording by recording, in bounded memory.

Converters of city-scale releases (nuScenes, nuPlan) cannot hold a location's trails: nuPlan's Las
Vegas alone has thousands of logs. Each converted recording is appended to a scratch trails file in the
map frame, while three small summaries grow: the coordinate sum (for the origin, the rounded mean trail
position), the set of occupied ``cell_m`` cells (for cropping the map's lanes to where trails drive,
which depends on the area, not on the number of trails) and the recording names. ``finish`` streams
the scratch file, shifted by the origin, into the dataset folder (atomically) and deletes it.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd

from trailtr_pl.format import (
    DatasetMeta,
    Lane,
    TrailFormatError,
    TrailsWriter,
    iter_trails,
    write_dataset_chunks,
)
from trailtr_pl.sources.lane_crop import lanes_near_points


class StreamedLocation:
    """Append recordings' trails (map frame, in trail-id order), then ``finish`` into a dataset folder."""

    def __init__(self, scratch: str | Path, *, cell_m: float = 2.0, rows_per_chunk: int = 1_000_000) -> None:
        self.scratch = Path(scratch)
        self.cell_m = float(cell_m)
        self.rows_per_chunk = int(rows_per_chunk)
        self._writer = TrailsWriter(self.scratch)
        self._sum = np.zeros(2)
        self._count = 0
        self._cells = np.zeros((0, 2), dtype=np.int64)
        self._pending: list[np.ndarray] = []
        self._pending_rows = 0
        self.recordings: set[str] = set()

    def append(self, trails: pd.DataFrame, source: str) -> None:
        """Add one recording's trails; ``source`` names it in errors."""
        if len(trails) == 0:
            return
        self._writer.append(trails, source=source)
        xy = trails[["x", "y"]].to_numpy(np.float64)
        self._sum += xy.sum(axis=0)
        self._count += len(xy)
        cells = np.unique(np.floor(xy / self.cell_m).astype(np.int64), axis=0)
        self._pending.append(cells)
        self._pending_rows += len(cells)
        if self._pending_rows > max(len(self._cells), 100_000):  # amortised: merging costs O(cells) per doubling
            self._merge_cells()
        self.recordings.update(trails["recording"].unique().tolist())

    def _merge_cells(self) -> None:
        self._cells = np.unique(np.concatenate([self._cells, *self._pending]), axis=0)
        self._pending, self._pending_rows = [], 0

    @property
    def origin(self) -> tuple[float, float]:
        return tuple(float(v) for v in np.round(self._sum / max(self._count, 1)))  # type: ignore[return-value]

    def discard(self) -> None:
        """Close and delete the scratch file without writing a dataset (every recording was skipped)."""
        try:
            self._writer.close()
        except TrailFormatError:  # an empty table, as expected here
            pass
        self.scratch.unlink(missing_ok=True)

    def finish(self, out: str | Path, *, meta: Callable[[tuple[float, float], int], DatasetMeta],
               lanes: Callable[[tuple[float, float]], list[Lane]], margin_m: float) -> Path:
        """Write the dataset folder ``out``.

        Args:
            meta: ``(origin, number of recordings) -> DatasetMeta``.
            lanes: ``origin -> the map's lanes`` in the shifted frame; cropped here to within
                ``margin_m`` (plus half a cell diagonal, so no lane near a trail is lost) of the trails.
        """
        self._writer.close()
        try:
            self._merge_cells()
            origin = self.origin
            occupied = (self._cells + 0.5) * self.cell_m - np.asarray(origin)
            kept = lanes_near_points(lanes(origin), occupied, margin_m=margin_m + self.cell_m / np.sqrt(2))

            def shifted():
                for chunk in iter_trails(self.scratch, rows_per_chunk=self.rows_per_chunk):
                    yield chunk.assign(x=chunk["x"] - origin[0], y=chunk["y"] - origin[1])

            return write_dataset_chunks(out, meta(origin, len(self.recordings)), shifted(), kept)
        finally:
            self.scratch.unlink(missing_ok=True)
