"""Trail statistics of a dataset split, and where two datasets differ most.

    python -m trailtr_pl.trail_stats dataset=sim_organic                     # train split (the default)
    python -m trailtr_pl.trail_stats dataset=folder dataset.path=DIR split=val
    python -m trailtr_pl.trail_stats dataset=sim_organic dataset@compare=av2 compare_split=val \\
        paths.data_root=../shared/data/real                                  # side by side

The split is read as training and evaluation read it (``prepare`` cache, ``read_dataset``,
``prepare_trails`` with the ``data`` settings, the fixed edge-to-edge evaluation grid ``grid_tiles``,
ground truth ``tile_targets`` of the support-filtered lanes). Statistics, pooled over the split's folders:

- per tile of the grid: moving trails, moving trail points and km driven per km of map lane in the
  tile, counted on the segments the trail grid rasterises (moving at >= ``data.min_speed_mps``,
  tracking gaps left out; a segment belongs to the tile its start lies in; tiles with at least
  ``min_tile_lane_m`` of lane), km of map lane, GT lines, and whether the tile has any GT line;
- per GT line of those tiles: the share of its length inside the trail mask (the cells some trail
  footprint covers, as the masked AP uses it), and whether that share is at least 80 %: short
  recordings cover a lane over part of its length, yet its whole line stays a target;
- per trail: duration, driven length and number of points; per pair of consecutive samples: the gap
  (time between them); per row: speed (the stored one, derived from positions where unknown), whether
  it is stationary (below ``stationary_speed_mps``), and the speed of the rows that are not;
- per moving point (motion speed >= ``min_speed_mps``, heading = direction of motion from the
  positions, as the trail grid bins it): the signed lateral offset from the nearest map lane whose
  direction is within ``yaw_tolerance_deg`` and that lies within ``max_offset_m``, split by lane kind
  (``lane`` on a road, ``connector`` through a junction), and again for the connectors that turn across
  the opposing traffic (``turn_across``: left turns in right-hand traffic, by at least
  ``TURN_ACROSS_DEG`` from their first to their last segment); whether such a lane exists (``on_lane``); the
  heading of motion minus that lane's heading; and the recorded yaw minus the heading of motion where
  the file stores a yaw (heading noise of the boxes).

Signs: the lateral offset is positive towards the kerb (right of the driving direction in right-hand
traffic, left in left-hand traffic, from ``meta.json``'s ``lefthand``) and headings are positive
counter-clockwise, mirrored the same way, so a left-hand town and its right-hand twin measure alike.

With ``tiles=training`` the first dataset's tile and moving-point statistics (``TILE_STATISTICS``,
``POINT_STATISTICS``) come instead from the first ``training_tiles`` augmented tiles that the ``data``
settings draw (``measure_training_tiles``): random centre and rotation, the kept share of the trails,
any recording window or trail randomisation, and the GT lines that the sample keeps. That is what a
model is trained on: the keep fraction and the recording window cut the trail amount well below the
recordings', and the trail randomisation moves the trails off their lanes. The moving-point statistics
come from the training tiles only when the trail randomisation is on (otherwise their points are
recorded ones); the per-trail and per-row statistics stay the recordings'.

With ``dataset@compare=PRESET`` the second dataset (split ``compare_split``) is measured the same way and
every statistic is compared: medians (means for shares) side by side, their ratio, the two-sample
Kolmogorov-Smirnov distance (the largest gap between the two CDFs, 0..1, scale-free, so statistics of
different units rank against each other; for a share it is the difference of the shares), and the share
of the compared values inside the first dataset's 1st..99th percentile (does the first cover the
second?). Rows are sorted by the KS distance, largest first.

Writes ``trail_stats.json``, ``trail_stats.md`` and PNG plots into ``<run folder>/trail_stats/``
(atomically: the folder appears complete or not at all).

The statistics are plain numpy functions of arrays (``per_trail``, ``sample_gaps``, ``lattice_tile_index``,
``match_points_to_lanes``, ``ks_distance``, ...); ``measure_dataset`` applies them to one dataset folder,
and only ``trail_stats`` (the entry point) reads the config.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from trailtr_pl.geometry import point_segment_distance, sample_polylines, wrap_angle

if TYPE_CHECKING:
    from trailtr_pl.data.dataset import RandomTileDataset, TargetSettings
    from trailtr_pl.data.raster import Segments
    from trailtr_pl.data.tiles import Tile
    from trailtr_pl.format import Lane, TrailDataset
    from trailtr_pl.geometry import PolylineSamples
    from trailtr_pl.grid import GridSpec

# name -> (label, unit, level, kind): kind "values" (a distribution of magnitudes), "signed" (a distribution
# around 0: compared by difference, not ratio) or "share" (0/1 per item, summarised by its mean).
STATISTICS: dict[str, tuple[str, str, str, str]] = {
    "trails_per_lane_km": ("moving trails per lane-km", "1/km", "tile", "values"),
    "points_per_lane_km": ("moving trail points per lane-km", "1/km", "tile", "values"),
    "trail_km_per_lane_km": ("km driven per lane-km (passes)", "km/km", "tile", "values"),
    "lane_km_per_tile": ("map lane length per tile", "km", "tile", "values"),
    "gt_lines_per_tile": ("GT lines per tile", "", "tile", "values"),
    "tile_has_gt": ("tiles with GT", "share", "tile", "share"),
    "gt_in_trail_mask": ("GT line length inside the trail mask", "share", "GT line", "values"),
    "gt_mostly_in_trail_mask": ("GT lines at least 80 % inside the trail mask", "share", "GT line", "share"),
    "track_duration_s": ("track duration", "s", "trail", "values"),
    "track_length_m": ("track length (driven)", "m", "trail", "values"),
    "track_points": ("points per track", "", "trail", "values"),
    "gap_s": ("gap between consecutive samples", "s", "sample", "values"),
    "speed_mps": ("speed", "m/s", "row", "values"),
    "moving_speed_mps": ("speed of the moving rows", "m/s", "moving row", "values"),
    "stationary": ("stationary rows", "share", "row", "share"),
    "lateral_offset_lane_m": ("lateral offset from lane, road lanes", "m", "moving point", "signed"),
    "lateral_offset_connector_m": ("lateral offset from lane, junction connectors", "m", "moving point", "signed"),
    "lateral_offset_turn_across_m": ("lateral offset from lane, connectors turning across traffic", "m", "moving point",
                                     "signed"),
    "on_lane": ("moving points on a direction-matched lane", "share", "moving point", "share"),
    "heading_vs_lane_deg": ("heading of motion minus lane heading", "deg", "moving point", "signed"),
    "yaw_vs_motion_deg": ("recorded yaw minus heading of motion", "deg", "moving point", "signed"),
}
TILE_SOURCES = ("grid", "training")  # where the first dataset's tile statistics come from (config key `tiles`)
LANE_STEP_M = 0.5  # lanes are sampled this finely for their length inside a tile


# ---------------------------------------------------------------------------------------------------
# Per trail and per sample
# ---------------------------------------------------------------------------------------------------

def run_starts(codes: np.ndarray) -> np.ndarray:
    """(R,) first row of each run of equal consecutive ``codes`` (one run per trail of a sorted table)."""
    codes = np.asarray(codes)
    if len(codes) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(np.r_[True, codes[1:] != codes[:-1]])


def per_trail(codes: np.ndarray, t: np.ndarray, xy: np.ndarray) -> dict[str, np.ndarray]:
    """Duration (s), driven length (m, sum of steps) and number of points of each trail.

    Args:
        codes: (N,) trail of each row, rows of a trail contiguous and in time order (the format's order).
        t: (N,) seconds; xy: (N, 2) metres.
    Returns:
        ``{"track_duration_s", "track_length_m", "track_points"}``, each (R,) in trail order.
    """
    t = np.asarray(t, dtype=np.float64)
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    starts = run_starts(codes)
    ends = np.r_[starts[1:], len(t)]
    owner = np.repeat(np.arange(len(starts)), ends - starts)
    step = np.hypot(*np.diff(xy, axis=0).T) if len(t) > 1 else np.zeros(0)
    same = owner[1:] == owner[:-1]
    length = np.bincount(owner[1:][same], weights=step[same], minlength=len(starts))
    return {"track_duration_s": t[ends - 1] - t[starts] if len(starts) else np.zeros(0),
            "track_length_m": length, "track_points": (ends - starts).astype(np.float64)}


def sample_gaps(codes: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(G,) time between consecutive samples of the same trail, in table order."""
    codes, t = np.asarray(codes), np.asarray(t, dtype=np.float64)
    if len(t) < 2:
        return np.zeros(0)
    return np.diff(t)[codes[1:] == codes[:-1]]


# ---------------------------------------------------------------------------------------------------
# Per tile
# ---------------------------------------------------------------------------------------------------

def inside_tile(xy: np.ndarray, tile: Tile) -> np.ndarray:
    """(P,) whether each world point lies in ``tile``: ``[-w/2, w/2) x [-h/2, h/2)`` in its own frame, as
    the grid's cells cover it."""
    uv = tile.world_to_tile(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
    half_w, half_h = tile.width_m / 2, tile.height_m / 2
    return (uv[:, 0] >= -half_w) & (uv[:, 0] < half_w) & (uv[:, 1] >= -half_h) & (uv[:, 1] < half_h)


def tile_trail_amount(segments: Segments, tile: Tile) -> tuple[float, float, float]:
    """Moving trails, moving points and metres driven in ``tile``, counted on the segments its trail grid
    rasterises (moving, tracking gaps left out, after any augmentation): a segment belongs to the tile
    its start lies in, so a point is a segment start and a trail counts if one of its segments does."""
    inside = inside_tile(segments.start, tile)
    driven = np.hypot(*(segments.end[inside] - segments.start[inside]).T).sum() if inside.any() else 0.0
    return float(np.unique(segments.trail[inside]).size), float(inside.sum()), float(driven)


def lane_length_in_tile(lanes: PolylineSamples, tile: Tile) -> float:
    """Metres of the sampled lanes inside ``tile`` (to within the sample step at its edges)."""
    return float(lanes.weight[inside_tile(lanes.xy, tile)].sum())


@dataclass
class TileRecord:
    """What the tile statistics need from one tile: map lane (m), moving trails and points and metres
    driven (``tile_trail_amount``), and the share of each GT line's length inside the trail mask."""

    lane_m: float
    trails: float
    points: float
    driven_m: float
    gt_in_mask: np.ndarray  # (N,) one per GT line of the tile


def tile_statistics(records: Sequence[TileRecord], *, min_tile_lane_m: float) -> dict[str, np.ndarray]:
    """The per-tile and per-GT-line statistics of ``STATISTICS`` from the tiles' records; the amounts per
    lane-km only over tiles with at least ``min_tile_lane_m`` of map lane."""
    lane_m = np.array([r.lane_m for r in records], dtype=np.float64)
    trails, points, driven = (np.array([getattr(r, k) for r in records], dtype=np.float64)
                              for k in ("trails", "points", "driven_m"))
    gt = np.array([len(r.gt_in_mask) for r in records], dtype=np.float64)
    enough = lane_m >= min_tile_lane_m
    inside = np.concatenate([r.gt_in_mask for r in records]) if records else np.zeros(0)
    return {"trails_per_lane_km": trails[enough] / (lane_m[enough] / 1000),
            "points_per_lane_km": points[enough] / (lane_m[enough] / 1000),
            "trail_km_per_lane_km": driven[enough] / lane_m[enough],
            "lane_km_per_tile": lane_m / 1000,
            "gt_lines_per_tile": gt,
            "tile_has_gt": (gt > 0).astype(np.float64),
            "gt_in_trail_mask": inside.astype(np.float64),
            "gt_mostly_in_trail_mask": (inside >= 0.8).astype(np.float64)}


TILE_STATISTICS = ("trails_per_lane_km", "points_per_lane_km", "trail_km_per_lane_km", "lane_km_per_tile",
                   "gt_lines_per_tile", "tile_has_gt", "gt_in_trail_mask", "gt_mostly_in_trail_mask")


# ---------------------------------------------------------------------------------------------------
# Lateral offset from the lanes
# ---------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class LaneMatch:
    """Nearest direction-matched lane of each point; unmatched points have lane -1 and NaN values."""

    lane: np.ndarray  # (P,) int64 index of the polyline
    offset_m: np.ndarray  # (P,) signed distance, positive to the RIGHT of the lane's direction
    lane_heading: np.ndarray  # (P,) rad, heading of the lane segment nearest to the point


def lane_pieces(polylines: Sequence[np.ndarray], piece_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The polylines' segments cut into pieces no longer than ``piece_m`` (zero-length segments dropped).

    Returns (Q, 2) piece starts, (Q, 2) piece ends and (Q,) owner polyline.
    """
    starts, ends, owners = [], [], []
    for i, p in enumerate(polylines):
        p = np.asarray(p, dtype=np.float64).reshape(-1, 2)
        starts.append(p[:-1])
        ends.append(p[1:])
        owners.append(np.full(max(len(p) - 1, 0), i, dtype=np.int64))
    if not starts:
        return np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
    a, b, owner = np.concatenate(starts), np.concatenate(ends), np.concatenate(owners)
    length = np.hypot(*(b - a).T)
    keep = length > 0
    a, b, owner, length = a[keep], b[keep], owner[keep], length[keep]
    per = np.maximum(1, np.ceil(length / piece_m)).astype(np.int64)
    seg = np.repeat(np.arange(len(a)), per)
    rank = np.arange(len(seg)) - np.repeat(np.cumsum(per) - per, per)
    frac0, frac1 = rank / per[seg], (rank + 1) / per[seg]
    delta = b[seg] - a[seg]
    return a[seg] + frac0[:, None] * delta, a[seg] + frac1[:, None] * delta, owner[seg]


def match_points_to_lanes(points: np.ndarray, headings: np.ndarray, polylines: Sequence[np.ndarray], *,
                          max_distance_m: float, yaw_tolerance_rad: float, piece_m: float = 2.0,
                          chunk: int = 20_000) -> LaneMatch:
    """For each point, the nearest polyline segment heading within ``yaw_tolerance_rad`` of the point's
    heading and at most ``max_distance_m`` away.

    The offset is the distance to that segment, signed by the side of the segment's line the point is
    on: positive to the right of the direction of travel, negative to the left (0 on the line).
    Distances are exact (point to segment); a k-d tree over short pieces of the lanes only preselects.
    """
    points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    headings = np.asarray(headings, dtype=np.float64).reshape(-1)
    lane = np.full(len(points), -1, dtype=np.int64)
    offset = np.full(len(points), np.nan)
    lane_heading = np.full(len(points), np.nan)
    a, b, owner = lane_pieces(polylines, piece_m)
    if len(points) == 0 or len(a) == 0:
        return LaneMatch(lane, offset, lane_heading)
    # A piece within r of a point has its midpoint within r + half its length (<= piece_m / 2).
    tree = cKDTree((a + b) / 2)
    piece_heading = np.arctan2(b[:, 1] - a[:, 1], b[:, 0] - a[:, 0])
    for lo in range(0, len(points), chunk):
        rows = np.arange(lo, min(lo + chunk, len(points)))
        hits = tree.query_ball_point(points[rows], r=max_distance_m + piece_m / 2)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            continue
        point = np.repeat(rows, counts)
        piece = np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])
        aligned = np.abs(wrap_angle(piece_heading[piece] - headings[point])) <= yaw_tolerance_rad
        point, piece = point[aligned], piece[aligned]
        distance = point_segment_distance(points[point], a[piece], b[piece])
        close = distance <= max_distance_m
        point, piece, distance = point[close], piece[close], distance[close]
        if len(point) == 0:
            continue
        order = np.lexsort((piece, distance, point))  # by point, then distance, then piece (ties: first lane)
        point, piece, distance = point[order], piece[order], distance[order]
        first = np.r_[True, point[1:] != point[:-1]]
        point, piece, distance = point[first], piece[first], distance[first]
        d = b[piece] - a[piece]
        rel = points[point] - a[piece]
        cross = d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]  # > 0: left of the direction
        lane[point] = owner[piece]
        offset[point] = -np.sign(cross) * distance
        lane_heading[point] = piece_heading[piece]
    return LaneMatch(lane, offset, lane_heading)


# ---------------------------------------------------------------------------------------------------
# Summaries and comparison
# ---------------------------------------------------------------------------------------------------

PERCENTILES = (1, 5, 25, 50, 75, 95, 99)


def summarise(values: np.ndarray) -> dict[str, float]:
    """Count, mean, std, min, max and the ``PERCENTILES`` (``p50`` = median) of the finite values."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return {"n": 0}
    pct = np.percentile(v, PERCENTILES)
    return {"n": int(len(v)), "mean": float(v.mean()), "std": float(v.std()), "min": float(v.min()),
            "max": float(v.max()), **{f"p{p}": float(x) for p, x in zip(PERCENTILES, pct, strict=True)}}


def ks_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Two-sample Kolmogorov-Smirnov statistic: max |F_a(x) - F_b(x)| over x (NaN if either is empty)."""
    a = np.sort(np.asarray(a, dtype=np.float64)[np.isfinite(a)])
    b = np.sort(np.asarray(b, dtype=np.float64)[np.isfinite(b)])
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    x = np.concatenate([a, b])
    return float(np.max(np.abs(np.searchsorted(a, x, side="right") / len(a)
                               - np.searchsorted(b, x, side="right") / len(b))))


def range_coverage(a: np.ndarray, b: np.ndarray, *, low: float = 1.0, high: float = 99.0) -> float:
    """Share of ``b``'s finite values within ``a``'s [``low``, ``high``] percentile range."""
    a = np.asarray(a, dtype=np.float64)[np.isfinite(a)]
    b = np.asarray(b, dtype=np.float64)[np.isfinite(b)]
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    lo, hi = np.percentile(a, [low, high])
    return float(np.mean((b >= lo) & (b <= hi)))


def _centre(values: np.ndarray, kind: str) -> float:
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if len(v) == 0:
        return float("nan")
    return float(v.mean() if kind == "share" else np.median(v))


def compare_statistics(a: Mapping[str, np.ndarray], b: Mapping[str, np.ndarray],
                       statistics: Mapping[str, tuple[str, str, str, str]] = STATISTICS) -> list[dict[str, Any]]:
    """One row per statistic present in both: centres (median, or mean of a share), ratio b / a (for a
    signed statistic the difference b - a instead, ``ratio`` NaN), KS distance, share of b in a's 1..99 %
    range; sorted by KS distance, largest first (NaN last)."""
    rows = []
    for name, (label, unit, level, kind) in statistics.items():
        if name not in a or name not in b:
            continue
        ca, cb = _centre(a[name], kind), _centre(b[name], kind)
        ratio = cb / ca if kind != "signed" and np.isfinite(ca) and np.isfinite(cb) and ca != 0 else float("nan")
        rows.append({"statistic": name, "label": label, "unit": unit, "level": level, "kind": kind,
                     "centre_a": ca, "centre_b": cb, "ratio": ratio,
                     "difference": cb - ca, "ks": ks_distance(a[name], b[name]),
                     "coverage": range_coverage(a[name], b[name]) if kind != "share" else float("nan"),
                     "n_a": int(np.isfinite(a[name]).sum()), "n_b": int(np.isfinite(b[name]).sum())})
    return sorted(rows, key=lambda r: (-r["ks"] if np.isfinite(r["ks"]) else np.inf))


# ---------------------------------------------------------------------------------------------------
# One dataset folder
# ---------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class StatsSettings:
    """What ``measure_dataset`` measures (the entry point fills it from ``stats.*`` and ``data.*``)."""

    min_speed_mps: float = 2.0  # moving points, for the lane match and headings
    stationary_speed_mps: float = 1.0
    max_offset_m: float = 2.5
    yaw_tolerance_deg: float = 30.0
    min_tile_lane_m: float = 30.0
    max_points: int | None = 200_000  # moving points matched to lanes per folder (evenly spread)
    max_tiles: int | None = None  # tiles per folder for the tile statistics (evenly spread)
    raster_min_speed_mps: float = 1.0  # data.min_speed_mps: the trail grid's moving segments


@dataclass
class DatasetValues:
    """The measured values of one folder (or of a pooled split): statistic name -> (K,) values."""

    name: str
    values: dict[str, np.ndarray] = field(default_factory=dict)
    counts: dict[str, float] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


# A connector whose last segment points this far (counter-clockwise in right-hand traffic) from its first
# turns across the opposing traffic: a left turn, where real drivers cut the inside (docs/sim_to_real.md).
TURN_ACROSS_DEG = 45.0


def lane_turn(points: np.ndarray) -> float:
    """Heading of a polyline's last segment minus its first's, wrapped to (-pi, pi] (counter-clockwise
    positive); 0 for a polyline of one segment or without length."""
    step = np.diff(np.asarray(points, dtype=np.float64).reshape(-1, 2), axis=0)
    step = step[np.hypot(step[:, 0], step[:, 1]) > 0]
    if len(step) < 2:
        return 0.0
    first, last = np.arctan2(step[0, 1], step[0, 0]), np.arctan2(step[-1, 1], step[-1, 0])
    return float(wrap_angle(np.array([last - first]))[0])


def lane_statistics(xy: np.ndarray, heading: np.ndarray, lanes: Sequence[Lane], *, mirror: float,
                    settings: StatsSettings) -> dict[str, np.ndarray]:
    """The lane-based moving-point statistics of (P, 2) points heading (P,) rad: whether a direction-matched
    lane is near (``on_lane``), the signed offset from it by lane kind and on connectors turning across
    the opposing traffic, and the heading minus its heading; ``mirror`` -1 flips the signs for left-hand
    traffic."""
    kinds = np.array([lane.kind for lane in lanes])
    across = (kinds == "connector") & (mirror * np.array([lane_turn(lane.points) for lane in lanes])
                                       >= np.radians(TURN_ACROSS_DEG))
    match = match_points_to_lanes(xy, heading, [lane.points for lane in lanes], max_distance_m=settings.max_offset_m,
                                  yaw_tolerance_rad=np.radians(settings.yaw_tolerance_deg))
    matched = match.lane >= 0
    values = {"on_lane": matched.astype(np.float64)}
    for kind in ("lane", "connector"):
        on_kind = matched & (kinds[np.maximum(match.lane, 0)] == kind)
        values[f"lateral_offset_{kind}_m"] = mirror * match.offset_m[on_kind]
    values["lateral_offset_turn_across_m"] = mirror * match.offset_m[matched & across[np.maximum(match.lane, 0)]]
    values["heading_vs_lane_deg"] = mirror * np.degrees(wrap_angle(heading[matched] - match.lane_heading[matched]))
    return values


def motion_of(trails: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    """(N,) heading (rad) and speed (m/s) of motion from the positions alone (``derive_motion``'s rule)."""
    from trailtr_pl.format import derive_motion

    derived = derive_motion(trails.assign(yaw=np.nan, speed=np.nan))
    return derived["yaw"].to_numpy(np.float64), derived["speed"].to_numpy(np.float64)


def _even(count: int, limit: int | None) -> np.ndarray:
    if limit is None or count <= limit:
        return np.arange(count)
    return np.unique(np.linspace(0, count - 1, limit).round().astype(np.int64))


def measure_dataset(dataset: TrailDataset, *, settings: StatsSettings = StatsSettings(),
                    grid: GridSpec, targets: TargetSettings | None = None,
                    progress: bool = False) -> DatasetValues:
    """Every statistic of ``STATISTICS`` for one dataset read with ``read_dataset(path, derive=False)``
    (stored yaw/speed, NaN where unknown); lane-based ones only when it has lanes. ``grid``: the tiles and
    points per GT line."""
    from trailtr_pl.data.dataset import GridTileDataset, TargetSettings, mask_support, prepare_trails
    from trailtr_pl.data.raster import rasterise_with_mask
    from trailtr_pl.data.targets import tile_targets
    from trailtr_pl.format import derive_motion

    targets = targets or TargetSettings()
    out = DatasetValues(dataset.meta.name)
    trails = dataset.trails
    codes = pd.factorize(trails["trail_id"], sort=False)[0].astype(np.int64)
    t = trails["t"].to_numpy(np.float64)
    xy = trails[["x", "y"]].to_numpy(np.float64)
    mirror = -1.0 if dataset.meta.lefthand else 1.0

    out.values.update(per_trail(codes, t, xy))
    out.values["gap_s"] = sample_gaps(codes, t)
    derived = derive_motion(trails)
    speed = derived["speed"].to_numpy(np.float64)
    out.values["speed_mps"] = speed[np.isfinite(speed)]
    out.values["stationary"] = (out.values["speed_mps"] < settings.stationary_speed_mps).astype(np.float64)
    out.values["moving_speed_mps"] = out.values["speed_mps"][out.values["speed_mps"] >= settings.stationary_speed_mps]
    out.counts.update(trails=int(codes.max(initial=-1) + 1), rows=len(trails))

    heading, motion_speed = motion_of(trails)
    moving = np.flatnonzero(np.isfinite(heading) & (motion_speed >= settings.min_speed_mps))
    stored_yaw = trails["yaw"].to_numpy(np.float64)
    with_yaw = moving[np.isfinite(stored_yaw[moving])]
    if len(with_yaw):
        out.values["yaw_vs_motion_deg"] = mirror * np.degrees(wrap_angle(stored_yaw[with_yaw] - heading[with_yaw]))
    out.counts["moving_rows"] = len(moving)

    lanes = dataset.lanes or []
    if not lanes:
        out.notes.append(f"{dataset.path}: no lanes.geojson (or no lanes in it): lane and tile statistics skipped")
        return out
    polylines = [lane.points for lane in lanes]
    picked = moving[_even(len(moving), settings.max_points)]
    out.values.update(lane_statistics(xy[picked], heading[picked], lanes, mirror=mirror, settings=settings))
    out.counts["matched_points"] = int(picked.size)

    try:
        # as training reads it: read_dataset's default derive=True fills unknown yaw and speed
        prepared = prepare_trails(replace(dataset, trails=derived), min_speed_mps=settings.raster_min_speed_mps,
                                  targets=targets)
    except ValueError as error:  # no moving segment at all: nothing to tile
        out.notes.append(f"{dataset.path}: no tiles ({error})")
        return out
    tiles = [tile for _, tile in GridTileDataset([prepared], grid=grid, targets=targets).tiles]
    tiles = [tiles[i] for i in _even(len(tiles), settings.max_tiles)]
    lane_samples = sample_polylines(polylines, LANE_STEP_M)
    iterator = tiles
    if progress and len(tiles) >= 100:
        from tqdm import tqdm

        iterator = tqdm(tiles, desc=f"tiles {dataset.meta.name}", unit="tile", leave=False)
    records = []
    for tile in iterator:
        segments = prepared.segments.take(prepared.index.query(tile))
        lines = tile_targets(prepared.graph, tile, num_points=grid.num_points, max_paths=targets.max_paths).points
        inside = np.zeros(0)
        if len(lines):
            # The trail mask as evaluation draws it (footprints, dilated by the smoothing); one direction
            # channel and no speed suffice for the mask, at a sixth of the cost.
            _, mask = rasterise_with_mask(segments, tile, bins=1, speed_channel=False, sigma=grid.sigma,
                                          min_speed_mps=grid.min_speed_mps, min_footprint_m=grid.min_footprint_m)
            inside = mask_support(np.asarray(lines), mask, tile)
        records.append(TileRecord(lane_length_in_tile(lane_samples, tile), *tile_trail_amount(segments, tile),
                                  gt_in_mask=inside))
    out.values.update(tile_statistics(records, min_tile_lane_m=settings.min_tile_lane_m))
    out.counts.update(tiles=len(tiles), lane_km=float(out.values["lane_km_per_tile"].sum()))
    return out


POINT_STATISTICS = ("lateral_offset_lane_m", "lateral_offset_connector_m", "lateral_offset_turn_across_m", "on_lane",
                    "heading_vs_lane_deg", "yaw_vs_motion_deg")


def measure_training_tiles(tiles: RandomTileDataset, lanes: Sequence[Sequence[Lane]], *, count: int,
                           settings: StatsSettings = StatsSettings(), name: str = "training tiles",
                           points: bool = True, with_yaw: bool = True, progress: bool = False) -> DatasetValues:
    """The tile and moving-point statistics (``TILE_STATISTICS``, ``POINT_STATISTICS``) of the first
    ``count`` augmented training tiles, as the training loader draws them: random centre, rotation and
    share of the trails, any recording window or trail randomisation of ``tiles``, and the GT lines that
    the sample keeps after its own support filter (``min_kept_support_fraction``), against its own trail
    mask.

    The moving points are the midpoints of the tile's drawn segments (moved, if randomised) at
    >= ``settings.min_speed_mps``, headed along the segment, as the trail grid bins them; they are matched
    to the map lanes as the recordings' points are, at most ``settings.max_points`` of them.

    Args:
        tiles: the training dataset; indices ``0 .. count-1`` are its first epoch(s), seeded as in training.
        lanes: for each of ``tiles.sources``, every map lane of that dataset, supported or not, as the grid
            tiles measure them.
        points: measure the moving points too (False: the tile statistics only).
        with_yaw: also the segments' yaw minus their direction (only where the recordings store a yaw).
    """
    from trailtr_pl.data.dataset import mask_support

    if len(lanes) != len(tiles.sources):
        raise ValueError(f"measure_training_tiles: {len(lanes)} lane lists for {len(tiles.sources)} datasets")
    lane_samples = [sample_polylines([lane.points for lane in source], LANE_STEP_M) for source in lanes]
    iterator = range(count)
    if progress:
        from tqdm import tqdm

        iterator = tqdm(iterator, desc=f"{name}", unit="tile", leave=False)
    records, moving_points = [], []
    for index in iterator:
        drawn = tiles.draw(index)
        gt = drawn.sample["gt_points"].numpy()
        inside = mask_support(gt, drawn.sample["mask"].numpy(), drawn.tile) if len(gt) else np.zeros(0)
        records.append(TileRecord(lane_length_in_tile(lane_samples[drawn.source_index], drawn.tile),
                                  *tile_trail_amount(drawn.segments, drawn.tile), gt_in_mask=inside))
        if not points:
            continue
        seg = drawn.segments
        step = seg.end - seg.start
        moving = inside_tile(seg.start, drawn.tile) & (seg.speed >= settings.min_speed_mps) & np.any(step != 0, axis=1)
        heading = np.arctan2(step[moving, 1], step[moving, 0])
        moving_points.append((np.full(int(moving.sum()), drawn.source_index),
                              (seg.start[moving] + seg.end[moving]) / 2, heading, seg.yaw[moving]))
    out = DatasetValues(name, values=tile_statistics(records, min_tile_lane_m=settings.min_tile_lane_m))
    out.counts.update(training_tiles=count)
    if not points:
        return out
    owner, xy, heading, yaw = (np.concatenate([p[k] for p in moving_points]) if moving_points else np.zeros(0)
                               for k in range(4))
    picked = _even(len(owner), settings.max_points)
    owner, xy, heading, yaw = owner[picked], xy.reshape(-1, 2)[picked], heading[picked], yaw[picked]
    parts: dict[str, list[np.ndarray]] = {key: [] for key in POINT_STATISTICS}
    for k, source in enumerate(tiles.sources):
        mine = owner == k
        if not mine.any():
            continue
        mirror = -1.0 if source.lefthand else 1.0
        if with_yaw:
            parts["yaw_vs_motion_deg"].append(mirror * np.degrees(wrap_angle(yaw[mine] - heading[mine])))
        if lanes[k]:
            for key, values in lane_statistics(xy[mine], heading[mine], lanes[k], mirror=mirror,
                                               settings=settings).items():
                parts[key].append(values)
    out.values.update({key: np.concatenate(arrays) for key, arrays in parts.items() if arrays})
    out.counts.update(training_points=int(len(owner)))
    return out


def pool(name: str, parts: Sequence[DatasetValues]) -> DatasetValues:
    """The values of several folders concatenated, counts summed, notes kept."""
    pooled = DatasetValues(name)
    for key in STATISTICS:
        arrays = [p.values[key] for p in parts if key in p.values]
        if arrays:
            pooled.values[key] = np.concatenate(arrays)
    for part in parts:
        for key, value in part.counts.items():
            pooled.counts[key] = pooled.counts.get(key, 0) + value
        pooled.notes += part.notes
    return pooled


# ---------------------------------------------------------------------------------------------------
# Report
# ---------------------------------------------------------------------------------------------------

def _fmt(x: float | None) -> str:
    """Three significant digits (thousands separated), "–" for a missing value."""
    if x is None or not np.isfinite(x):
        return "–"
    return f"{x:,.0f}" if abs(x) >= 1000 else f"{x:.3g}"


def _range(values: np.ndarray, kind: str) -> str:
    s = summarise(values)
    if not s["n"]:
        return "–"
    if kind == "share":
        return f"{100 * s['mean']:.1f} %"
    return f"{_fmt(s['p50'])} ({_fmt(s['p5'])} – {_fmt(s['p95'])})"


def _change(row: Mapping[str, Any]) -> str:
    if row["kind"] == "signed":
        return f"Δ {row['difference']:+.3g}" if np.isfinite(row["difference"]) else "–"
    return _fmt(row["ratio"])


def single_table(data: DatasetValues) -> str:
    lines = [f"| {data.name} | unit | n | mean | median (p5 – p95) |", "|---|---|---|---|---|"]
    for name, (label, unit, _, kind) in STATISTICS.items():
        if name not in data.values:
            continue
        s = summarise(data.values[name])
        lines.append(f"| {label} | {unit} | {s['n']:,} | {_fmt(s.get('mean', float('nan')))} | "
                     f"{_range(data.values[name], kind)} |")
    return "\n".join(lines)


def comparison_table(a: DatasetValues, b: DatasetValues, rows: Sequence[Mapping[str, Any]]) -> str:
    lines = [f"| statistic (sorted by KS) | unit | {a.name}: median (p5 – p95) | {b.name}: median (p5 – p95) "
             f"| ratio (Δ if signed) | KS | {b.name} inside {a.name}'s p1–p99 |", "|---|---|---|---|---|---|---|"]
    for row in rows:
        name, kind = row["statistic"], row["kind"]
        coverage = f"{100 * row['coverage']:.0f} %" if np.isfinite(row["coverage"]) else "–"
        lines.append(f"| {row['label']} | {row['unit']} | {_range(a.values[name], kind)} | "
                     f"{_range(b.values[name], kind)} | {_change(row)} | {row['ks']:.2f} | {coverage} |")
    return "\n".join(lines)


def differences_text(a: DatasetValues, b: DatasetValues, rows: Sequence[Mapping[str, Any]], top: int = 5) -> str:
    lines = [f"Where {b.name} differs most from {a.name} (KS distance; centre = median, or share):"]
    for row in rows[:top]:
        centre = (lambda x: f"{100 * x:.1f} %") if row["kind"] == "share" else _fmt
        lines.append(f"  {row['label']}: KS {row['ks']:.2f}, {centre(row['centre_a'])} vs "
                     f"{centre(row['centre_b'])} {row['unit'] if row['kind'] != 'share' else ''}".rstrip()
                     + (f" ({_change(row)})" if row["kind"] == "signed" else f" (ratio {_change(row)})"))
    return "\n".join(lines)


def plot_overview(datasets: Sequence[DatasetValues], path: Path, *, names: Sequence[str] | None = None) -> None:
    """One histogram panel per distribution statistic (datasets overlaid, density), one bar panel of shares."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(names or [n for n, spec in STATISTICS.items() if spec[3] != "share"
                           and any(n in d.values and len(d.values[n]) for d in datasets)])
    shares = [n for n, spec in STATISTICS.items() if spec[3] == "share" and any(n in d.values for d in datasets)]
    panels = len(names) + int(bool(shares))
    cols = min(4, max(panels, 1))
    rows = int(np.ceil(panels / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols, 2.8 * rows), layout="constrained", squeeze=False)
    colours = ["tab:blue", "tab:orange", "tab:green"]
    for ax, name in zip(axes.flat, names, strict=False):
        present = [d.values[name][np.isfinite(d.values[name])] for d in datasets if name in d.values]
        present = [v for v in present if len(v)]
        pooled = np.concatenate(present)
        lo, hi = np.percentile(pooled, [0.5, 99.5])
        log = lo > 0 and hi / lo > 100
        bins = np.geomspace(lo, hi, 41) if log else np.linspace(lo, hi if hi > lo else lo + 1, 41)
        for k, d in enumerate(datasets):
            if name in d.values and len(d.values[name]):
                ax.hist(np.clip(d.values[name], bins[0], bins[-1]), bins=bins, density=True, histtype="step",
                        color=colours[k % 3], label=d.name, linewidth=1.4)
        if log:
            ax.set_xscale("log")
        label, unit, level, _ = STATISTICS[name]
        ax.set_title(f"{label}\n(per {level})", fontsize=8)
        ax.set_xlabel(unit, fontsize=7)
        ax.tick_params(labelsize=6)
    if shares:
        ax = axes.flat[len(names)]
        width = 0.8 / len(datasets)
        for k, d in enumerate(datasets):
            values = [100 * float(np.mean(d.values[n])) if n in d.values and len(d.values[n]) else 0 for n in shares]
            ax.bar(np.arange(len(shares)) + k * width, values, width, color=colours[k % 3], label=d.name)
        ax.set_xticks(np.arange(len(shares)) + width * (len(datasets) - 1) / 2,
                      [STATISTICS[n][0] for n in shares], fontsize=6, rotation=20)
        ax.set_ylabel("%", fontsize=7)
        ax.set_title("shares", fontsize=8)
        ax.tick_params(labelsize=6)
    for ax in list(axes.flat)[panels:]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_lateral(datasets: Sequence[DatasetValues], path: Path, max_offset_m: float) -> None:
    """Histograms of the signed lateral offset, one panel per lane kind."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.4), layout="constrained", sharex=True)
    bins = np.linspace(-max_offset_m, max_offset_m, 51)
    for ax, kind in zip(axes, ("lane", "connector"), strict=True):
        for k, d in enumerate(datasets):
            v = d.values.get(f"lateral_offset_{kind}_m", np.zeros(0))
            if len(v):
                ax.hist(v, bins=bins, density=True, histtype="step", linewidth=1.5,
                        color=["tab:blue", "tab:orange", "tab:green"][k % 3],
                        label=f"{d.name}: median {np.median(v):+.2f} m, IQR {np.subtract(*np.percentile(v, [75, 25])):.2f} m")
        ax.axvline(0, color="grey", linewidth=0.8)
        ax.set_title(f"lateral offset from {'road lanes' if kind == 'lane' else 'junction connectors'}", fontsize=9)
        ax.set_xlabel("m (+ = kerb side)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def report_record(datasets: Sequence[DatasetValues], rows: Sequence[Mapping[str, Any]] | None,
                  settings: StatsSettings, meta: Mapping[str, Any]) -> dict[str, Any]:
    def clean(x: Any) -> Any:
        if isinstance(x, float) and not np.isfinite(x):
            return None
        return x

    return {**meta, "settings": {k: getattr(settings, k) for k in settings.__dataclass_fields__},
            "statistics": {n: {"label": s[0], "unit": s[1], "per": s[2], "kind": s[3]} for n, s in STATISTICS.items()},
            "datasets": [{"name": d.name, "counts": d.counts, "notes": d.notes,
                          "summaries": {n: {k: clean(v) for k, v in summarise(d.values[n]).items()}
                                        for n in STATISTICS if n in d.values}} for d in datasets],
            "comparison": None if rows is None else [{k: clean(v) for k, v in row.items()} for row in rows]}


# ---------------------------------------------------------------------------------------------------
# Entry point
# ---------------------------------------------------------------------------------------------------

def _measure_split(label: str, folders: Sequence[Path], settings: StatsSettings, grid: GridSpec,
                   targets: TargetSettings) -> DatasetValues:
    from trailtr_pl.format import read_dataset

    parts = []
    for k, folder in enumerate(folders, 1):
        began = time.perf_counter()
        part = measure_dataset(read_dataset(folder, derive=False), settings=settings, grid=grid,
                               targets=targets, progress=True)
        parts.append(part)
        c = part.counts
        print(f"[trail_stats] {label} {k}/{len(folders)} {folder.name}: {c.get('trails', 0):,} trails, "
              f"{c.get('rows', 0):,} rows, {int(c.get('tiles', 0)):,} tiles, {c.get('lane_km', 0):.1f} lane-km "
              f"({time.perf_counter() - began:.1f} s)", flush=True)
        for note in part.notes:
            print(f"warning: {note}", file=sys.stderr)
    return pool(label, parts)


def _with_training_tiles(cfg: Any, recorded: DatasetValues, folders: Sequence[Path], grid: GridSpec,
                         settings: StatsSettings, count: int) -> DatasetValues:
    """``recorded`` with its tile statistics measured on ``count`` augmented training tiles of ``folders``,
    drawn by the data module of ``cfg.data`` as training draws them (the rest stays the recordings')."""
    from trailtr_pl.config import build_datamodule
    from trailtr_pl.data.dataset import RandomTileDataset
    from trailtr_pl.errors import ConfigError
    from trailtr_pl.format import find_datasets, read_dataset

    module = build_datamodule(cfg, grid, train_dirs=[str(f) for f in folders], val_dirs=[], test_dirs=[])
    module.setup("fit")
    tiles = module.datasets.get("train")
    if not isinstance(tiles, RandomTileDataset):
        raise ConfigError("tiles=training: data.augment is false, so training reads the fixed grid tiles, "
                          "which tiles=grid measures already")
    # The data module prepares the datasets found under each folder in this order.
    lanes = [list(read_dataset(found, derive=False).lanes or []) for folder in folders for found in find_datasets(folder)]
    began = time.perf_counter()
    # Without trail randomisation a training tile's points are recorded ones; their statistics stay the
    # recordings', whose headings come from central differences at the rows rather than from segment
    # chords (on a curve the two differ by half a step's turn, which would pass for yaw noise).
    drawn = measure_training_tiles(tiles, lanes, count=count, settings=settings, progress=True,
                                   points=tiles.randomise is not None,
                                   with_yaw="yaw_vs_motion_deg" in recorded.values,
                                   name=f"{recorded.name} training tiles")
    print(f"[trail_stats] {recorded.name}: {count:,} training tiles drawn as training draws them "
          f"(keep fraction {list(tiles.keep_fraction)} {tiles.keep_scale}, recording window "
          f"{'on' if tiles.window is not None else 'off'}, trail randomisation "
          f"{'on' if tiles.randomise is not None else 'off'}; {time.perf_counter() - began:.1f} s)", flush=True)
    return DatasetValues(f"{recorded.name} (training tiles)", values={**recorded.values, **drawn.values},
                         counts={**recorded.counts, **drawn.counts}, notes=recorded.notes)


def _resolved(cfg: Any, key: str) -> dict[str, Any]:
    """The dataset preset at ``key`` as plain containers; a missing value (``dataset=folder`` without
    ``dataset.path``) is a ConfigError naming it."""
    from omegaconf import OmegaConf
    from omegaconf.errors import OmegaConfBaseException

    from trailtr_pl.errors import ConfigError

    try:
        return OmegaConf.to_container(cfg[key], resolve=True, throw_on_missing=True)
    except OmegaConfBaseException as error:
        missing = getattr(error, "full_key", None) or key
        raise ConfigError(f"{key}: cannot be resolved ({type(error).__name__} at {missing}: "
                          f"{str(error).splitlines()[0]}); a folder preset needs its path, e.g. "
                          f"{key}.path=DIR") from None


def _check_compare_split(cfg: Any) -> str:
    from trailtr_pl.settings import check_split

    return check_split(cfg, key="compare_split", dataset_key="compare")


def settings_from_config(cfg: Any) -> StatsSettings:
    from trailtr_pl.settings import integer, number

    return StatsSettings(
        min_speed_mps=number(cfg, "stats.min_speed_mps", minimum=0.0),
        stationary_speed_mps=number(cfg, "stats.stationary_speed_mps", minimum=0.0),
        max_offset_m=number(cfg, "stats.max_offset_m", minimum=0.0, strict=True),
        yaw_tolerance_deg=number(cfg, "stats.yaw_tolerance_deg", minimum=0.0, strict=True),
        min_tile_lane_m=number(cfg, "stats.min_tile_lane_m", minimum=0.0, strict=True),
        max_points=integer(cfg, "stats.max_points", minimum=1, allow_none=True),
        max_tiles=integer(cfg, "stats.max_tiles", minimum=1, allow_none=True),
        raster_min_speed_mps=number(cfg, "data.min_speed_mps", minimum=0.0))


def trail_stats(cfg: Any) -> dict[str, Any]:
    """Entry point: measure ``dataset``/``split`` (and ``compare``/``compare_split``), print, write the report."""
    from trailtr_pl.atomic import atomic_directory
    from trailtr_pl.config import build_datamodule, grid_from_config
    from trailtr_pl.dataset_cache import prepare_dataset, prepare_from_config
    from trailtr_pl.errors import ConfigError
    from trailtr_pl.settings import check_grid, check_split, integer

    began = time.perf_counter()
    check_grid(cfg)
    _resolved(cfg, "dataset")
    split = check_split(cfg)
    other = _resolved(cfg, "compare") if cfg.get("compare") is not None else None
    compare_split = _check_compare_split(cfg) if other is not None else None
    settings = settings_from_config(cfg)
    grid = grid_from_config(cfg)
    targets = build_datamodule(cfg, grid).targets  # only for its target settings: the ones training uses

    tile_source = cfg.get("tiles", "grid")
    if tile_source not in TILE_SOURCES:
        raise ConfigError(f"tiles: must be one of {', '.join(TILE_SOURCES)}, got {tile_source!r}")
    training_tiles = integer(cfg, "training_tiles", minimum=1)
    folders = prepare_from_config(cfg, only=[split])[split]
    datasets = [_measure_split(f"{cfg.dataset.name}/{split}", folders, settings, grid, targets)]
    if tile_source == "training":
        datasets[0] = _with_training_tiles(cfg, datasets[0], folders, grid, settings, training_tiles)
    if other is not None:
        folders = prepare_dataset(name=other["name"], splits=other.get("splits") or {}, cache_dir=cfg.paths.cache_dir,
                                  only=[compare_split], rebuild=bool(cfg.get("rebuild", False)))[compare_split]
        datasets.append(_measure_split(f"{other['name']}/{compare_split}", folders, settings, grid, targets))

    rows = compare_statistics(datasets[0].values, datasets[1].values) if len(datasets) == 2 else None
    if rows is None:
        text = single_table(datasets[0])
    else:
        text = comparison_table(datasets[0], datasets[1], rows) + "\n\n" + differences_text(datasets[0], datasets[1],
                                                                                            rows)
    print(text)

    output_dir = Path(cfg.paths.output_dir)
    target = output_dir / "trail_stats"
    meta = {"dataset": cfg.dataset.name, "split": split, "tiles": tile_source,
            "training_tiles": training_tiles if tile_source == "training" else None, "compare": None if compare_split is None else
            cfg.compare.name, "compare_split": compare_split,
            "tile": {"width_m": grid.tile_width_m, "height_m": grid.tile_height_m},
            "wall_seconds": round(time.perf_counter() - began, 1)}
    record = report_record(datasets, rows, settings, meta)
    title = " vs ".join(d.name for d in datasets)
    with atomic_directory(target, replace=True) as staging:
        (staging / "trail_stats.json").write_text(json.dumps(record, indent=2, allow_nan=False) + "\n")
        (staging / "trail_stats.md").write_text(f"# Trail statistics: {title}\n\n{text}\n\n"
                                                f"Tiles {grid.tile_width_m:g} m x {grid.tile_height_m:g} m; "
                                                f"settings: {record['settings']}\n")
        plot_overview(datasets, staging / "overview.png")
        plot_lateral(datasets, staging / "lateral_offset.png", settings.max_offset_m)
    print(f"[trail_stats] {time.perf_counter() - began:.0f} s; report written to {target} "
          f"(trail_stats.json, trail_stats.md, overview.png, lateral_offset.png)")
    return record


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("trail_stats", trail_stats)


if __name__ == "__main__":
    _main()
