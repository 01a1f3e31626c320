"""The trail dataset format (``trailtr-trails/1``): one folder per map area, read, written and validated.

Layout: ``meta.json`` (DatasetMeta), ``trails.parquet`` (one row per vehicle observation, columns
TRAIL_COLUMNS), optional ``lanes.geojson`` (directed centerlines, Lane). See docs/trail-format.md.

Helpers beyond the contract: ``make_trails(**columns)`` builds a typed, sorted trails frame from arrays
with defaults (yaw/speed/length NaN, kind "object", category/recording ""); ``validate_trails`` /
``validate_lanes`` / ``validate_meta`` check in-memory objects; ``derive_motion`` fills NaN yaw/speed; ``thin_trails``
keeps one row per sampling interval;
``check_successor_gaps`` lists successor links whose endpoints do not meet.
"""

from __future__ import annotations

from .dataset import TrailDataset, find_datasets, read_dataset, write_dataset, write_dataset_chunks
from .lanes import Lane, check_successor_gaps, read_lanes, validate_lanes
from .meta import DatasetMeta, read_meta, validate_meta
from .motion import derive_motion, thin_trails, wrap_angle
from .schema import (
    CATEGORIES,
    FORMAT_VERSION,
    LANE_KINDS,
    LANES_FILE,
    META_FILE,
    TRAIL_COLUMNS,
    TRAIL_DTYPES,
    TRAIL_KINDS,
    TRAILS_FILE,
    TrailFormatError,
)
from .trails import (
    TrailsWriter,
    coerce_trails,
    iter_trails,
    make_trails,
    read_trails,
    sort_trails,
    validate_trails,
)

__all__ = [
    "CATEGORIES", "FORMAT_VERSION", "LANE_KINDS", "LANES_FILE", "META_FILE", "TRAIL_COLUMNS", "TRAIL_DTYPES",
    "TRAIL_KINDS", "TRAILS_FILE", "DatasetMeta", "TrailsWriter", "Lane", "TrailDataset", "TrailFormatError",
    "check_successor_gaps", "coerce_trails", "derive_motion", "find_datasets", "iter_trails", "make_trails", "read_dataset",
    "read_lanes", "read_meta", "read_trails", "sort_trails", "thin_trails", "validate_lanes", "validate_meta",
    "validate_trails", "wrap_angle", "write_dataset", "write_dataset_chunks",
]
