"""Reference implementations and checks shared by several test modules (one copy of each)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from pathlib import Path

import numpy as np
import pandas as pd
from shapely.geometry import LineString, box

from fixtures_lane_checks import successor_gap_share, yaw_matched_share
from trailtr_pl.data.dataset import prepare_trails
from trailtr_pl.format import TrailDataset
from trailtr_pl.synthetic import road_grid_dataset


def reference_clip(p: np.ndarray, rect: tuple[float, float, float, float]) -> list[np.ndarray]:
    """Clip a polyline to ``rect`` = (xmin, ymin, xmax, ymax) segment by segment with shapely, chaining
    parts that meet at an inside vertex (the reference of ``geometry.clip_polylines_to_rect``)."""
    pieces: list[list[np.ndarray]] = []
    chained = False
    for a, b in zip(p[:-1], p[1:], strict=True):
        part = LineString([a, b]).intersection(box(*rect))
        if not isinstance(part, LineString) or part.length == 0:
            chained = False
            continue
        xy = np.asarray(part.coords)
        if np.dot(xy[-1] - xy[0], b - a) < 0:  # shapely may return the part reversed
            xy = xy[::-1]
        if chained and np.allclose(xy[0], a):
            pieces[-1].append(xy[1])
        else:
            pieces.append([xy[0], xy[1]])
        chained = np.allclose(xy[1], b)
    return [np.array(q) for q in pieces]


# Real-data checks of the converters. Thresholds are per source on purpose, each the value measured on
# its samples: AV2 logs always have successor links, a CommonRoad scenario may have none.

def assert_trails_follow_lanes(datasets: Iterable, *, min_share: float = 0.70,
                               trails_of: Callable[[object], pd.DataFrame] | None = None) -> None:
    """Moving vehicles drive on their lanes, in the lanes' direction (``yaw_matched_share``)."""
    for dataset in datasets:
        trails = trails_of(dataset) if trails_of is not None else dataset.trails
        share = yaw_matched_share(trails, dataset.lanes)
        print(f"{dataset.meta.name}: yaw-matched support share {share:.3f}")
        assert share >= min_share, dataset.meta.name


def assert_successor_endpoints_coincide(datasets: Iterable, *, min_share: float, links_required: bool,
                                        tol_m: float = 0.1) -> None:
    """A lane's end meets its successors' starts within ``tol_m`` for at least ``min_share`` of the links."""
    for dataset in datasets:
        share, links = successor_gap_share(dataset.lanes, tol_m=tol_m)
        print(f"{dataset.meta.name}: {share:.3f} of {links} successor links within {tol_m} m")
        if links_required:
            assert links > 0 and share >= min_share, dataset.meta.name
        else:
            assert links == 0 or share >= min_share, dataset.meta.name


def two_small_towns() -> list:
    """Two prepared 2 x 2-block grid towns of 40 and 25 trails (the tile-sampling tests' sources)."""
    sources = []
    for k, trails in enumerate((40, 25)):
        meta, frame, lanes = road_grid_dataset(np.random.default_rng(k), blocks=2, block_m=60.0, trails=trails,
                                               dt=0.2, name=f"town{k}")
        sources.append(prepare_trails(TrailDataset(Path("."), meta, frame, lanes)))
    return sources


def assert_samples_equal(a: dict, b: dict) -> None:
    """Two tile samples are the same: meta, truncation flags, and every tensor byte for byte (dtype, shape)."""
    assert a["meta"] == b["meta"]
    for key in ("grid", "mask", "tile_pose", "gt_points", "gt_points_norm"):
        assert a[key].dtype == b[key].dtype and a[key].shape == b[key].shape, key
        assert a[key].numpy().tobytes() == b[key].numpy().tobytes(), key
    assert a["gt_truncated"] == b["gt_truncated"]
