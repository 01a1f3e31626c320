"""Yaw-matched trail support of HD-map lanes.

The HD map holds lanes nobody drove in the recordings (closed roads, the opposite carriageway of a one-way
observation, parking aisles); the network cannot see them in the trail raster, so they are removed from
the ground truth. A lane sample is *supported* when a trail segment passes within half a lane width of it
while moving roughly in the lane's direction.

Definitions (the slow reference in ``tests/test_support.py`` follows them literally):
- lane samples: midpoints of ``ceil(L / sample_step_m)`` equal sub-intervals of each lane, each standing
  for its share of the lane length (``geometry.sample_polylines``);
- trail segments: consecutive rows of one trail with ``dt > 0``, displacement speed ``>= min_speed_mps``
  and length ``<= max_segment_m`` (longer ones are tracking gaps, not driving); the segment direction is
  its displacement, so reversing vehicles count for the direction they actually move in;
- a sample is supported by a segment when ``distance <= width / 2`` (the lane's width, or
  ``default_lane_width_m``) and ``|heading difference| <= yaw_tolerance_deg``.

Connectors follow the same rule as lanes: turns through a junction are driven less often, but a
connector with no trail in the recordings is exactly a turn the network cannot infer.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from trailtr_pl.geometry import point_segment_distance, polyline_length, sample_polylines, wrap_angle

if TYPE_CHECKING:
    from trailtr_pl.format import Lane

# Lane samples are queried in chunks so the candidate-pair lists stay small on dense recordings.
_QUERY_CHUNK = 20_000


def lane_half_widths(lanes: Sequence[Lane], *, default_lane_width_m: float) -> np.ndarray:
    """(L,) half width of each lane; a missing or non-positive width falls back to the default."""
    widths = np.array(
        [np.nan if lane.width is None else float(lane.width) for lane in lanes], dtype=np.float64
    )
    widths = np.where(np.isfinite(widths) & (widths > 0), widths, default_lane_width_m)
    return widths / 2


def trail_segments(
    trails: pd.DataFrame, *, min_speed_mps: float, max_segment_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """Moving segments of all trails.

    Args:
        trails: the format's trail table, sorted by (trail_id, t).
    Returns:
        (S, 2) segment starts and (S, 2) segment ends, world metres.
    """
    if len(trails) < 2:
        return np.zeros((0, 2)), np.zeros((0, 2))
    xy = trails[["x", "y"]].to_numpy(dtype=np.float64)
    t = trails["t"].to_numpy(dtype=np.float64)
    ids = trails["trail_id"].to_numpy()
    step = np.diff(xy, axis=0)
    length = np.hypot(step[:, 0], step[:, 1])
    dt = np.diff(t)
    same = ids[1:] == ids[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed = np.where(dt > 0, length / dt, 0.0)
    moving = same & (dt > 0) & (speed >= min_speed_mps) & (length <= max_segment_m) & (length > 0)
    idx = np.flatnonzero(moving)
    return xy[idx], xy[idx + 1]


def _densify_segments(start: np.ndarray, end: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points along each segment, endpoints included, at spacing <= ``spacing``.

    (S, 2), (S, 2) -> (P, 2) points and (P,) index of their segment.
    """
    length = np.hypot(*(end - start).T)
    per = np.ceil(length / spacing).astype(np.int64) + 1
    seg = np.repeat(np.arange(len(start)), per)
    rank = np.arange(len(seg)) - np.repeat(np.cumsum(per) - per, per)
    frac = rank / (per[seg] - 1)
    return start[seg] + frac[:, None] * (end[seg] - start[seg]), seg


def sample_support(
    sample_xy: np.ndarray,
    sample_heading: np.ndarray,
    sample_radius: np.ndarray,
    seg_start: np.ndarray,
    seg_end: np.ndarray,
    *,
    yaw_tolerance_rad: float,
) -> np.ndarray:
    """Whether each sample has a segment within its radius heading within the tolerance.

    Args:
        sample_xy: (T, 2); sample_heading: (T,) rad; sample_radius: (T,) metres.
        seg_start, seg_end: (S, 2) trail segments.
    Returns:
        (T,) bool.
    """
    supported = np.zeros(len(sample_xy), dtype=bool)
    if len(sample_xy) == 0 or len(seg_start) == 0:
        return supported
    # A segment point within r of a sample is within r + spacing/2 of some densified point, so the ball
    # query finds a superset of the true candidates; the exact segment distance then decides.
    spacing = max(0.5, float(sample_radius.min()))
    dense_xy, dense_seg = _densify_segments(seg_start, seg_end, spacing)
    tree = cKDTree(dense_xy)
    seg_heading = np.arctan2(*(seg_end - seg_start)[:, ::-1].T)
    for lo in range(0, len(sample_xy), _QUERY_CHUNK):
        chunk = slice(lo, lo + _QUERY_CHUNK)
        hits = tree.query_ball_point(sample_xy[chunk], r=sample_radius[chunk] + spacing / 2)
        counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
        if counts.sum() == 0:
            continue
        sample = lo + np.repeat(np.arange(len(hits)), counts)
        seg = dense_seg[np.concatenate([np.asarray(h, dtype=np.int64) for h in hits])]
        aligned = np.abs(wrap_angle(seg_heading[seg] - sample_heading[sample])) <= yaw_tolerance_rad
        sample, seg = sample[aligned], seg[aligned]
        close = (
            point_segment_distance(sample_xy[sample], seg_start[seg], seg_end[seg]) <= sample_radius[sample]
        )
        supported[sample[close]] = True
    return supported


def lane_support_fractions(
    lanes: Sequence[Lane],
    trails: pd.DataFrame,
    *,
    yaw_tolerance_deg: float = 30.0,
    min_speed_mps: float = 1.0,
    default_lane_width_m: float = 3.5,
    sample_step_m: float = 1.0,
    max_segment_m: float = 30.0,
) -> np.ndarray:
    """(L,) length share of each lane supported by trails moving in its direction (see module doc)."""
    if len(lanes) == 0:
        return np.zeros(0)
    seg_start, seg_end = trail_segments(trails, min_speed_mps=min_speed_mps, max_segment_m=max_segment_m)
    return polyline_support_fractions(
        [lane.points for lane in lanes],
        lane_half_widths(lanes, default_lane_width_m=default_lane_width_m),
        seg_start,
        seg_end,
        yaw_tolerance_deg=yaw_tolerance_deg,
        sample_step_m=sample_step_m,
    )


def polyline_support_fractions(
    polylines: Sequence[np.ndarray],
    half_widths: np.ndarray,
    seg_start: np.ndarray,
    seg_end: np.ndarray,
    *,
    yaw_tolerance_deg: float = 30.0,
    sample_step_m: float = 1.0,
) -> np.ndarray:
    """(L,) length share of each directed polyline (K_i, 2) supported by the moving segments from
    ``seg_start`` (S, 2) to ``seg_end`` (S, 2): within its half width (L,), heading within the tolerance
    (the rule of the module docstring)."""
    if len(polylines) == 0:
        return np.zeros(0)
    samples = sample_polylines(list(polylines), sample_step_m)
    supported = sample_support(
        samples.xy,
        samples.heading,
        np.asarray(half_widths, dtype=np.float64)[samples.owner],
        seg_start,
        seg_end,
        yaw_tolerance_rad=np.deg2rad(yaw_tolerance_deg),
    )
    count = len(polylines)
    total = np.bincount(samples.owner, weights=samples.weight, minlength=count)
    covered = np.bincount(samples.owner, weights=samples.weight * supported, minlength=count)
    # A zero-length line has one sample of zero weight: its share is that sample's verdict.
    point_line = np.bincount(samples.owner, weights=supported, minlength=count) > 0
    return np.where(total > 0, covered / np.where(total > 0, total, 1.0), point_line.astype(np.float64))


def filter_supported_lanes(
    lanes: Sequence[Lane],
    trails: pd.DataFrame,
    *,
    min_support_fraction: float = 0.5,
    yaw_tolerance_deg: float = 30.0,
    min_speed_mps: float = 1.0,
    default_lane_width_m: float = 3.5,
    sample_step_m: float = 1.0,
    max_segment_m: float = 30.0,
) -> list[Lane]:
    """Lanes whose supported share is >= ``min_support_fraction``, in input order.

    Returned lanes are new objects of the input lanes' class whose successors only name kept lanes.
    """
    fractions = lane_support_fractions(
        lanes,
        trails,
        yaw_tolerance_deg=yaw_tolerance_deg,
        min_speed_mps=min_speed_mps,
        default_lane_width_m=default_lane_width_m,
        sample_step_m=sample_step_m,
        max_segment_m=max_segment_m,
    )
    kept = [lane for lane, f in zip(lanes, fractions, strict=True) if f >= min_support_fraction]
    kept_ids = {lane.id for lane in kept}
    return [
        type(lane)(
            id=lane.id,
            kind=lane.kind,
            points=lane.points,
            successors=tuple(s for s in lane.successors if s in kept_ids),
            width=lane.width,
        )
        for lane in kept
    ]


def coverage(
    lanes: Sequence[Lane],
    trails: pd.DataFrame,
    *,
    yaw_tolerance_deg: float = 30.0,
    min_speed_mps: float = 1.0,
    default_lane_width_m: float = 3.5,
    sample_step_m: float = 1.0,
    max_segment_m: float = 30.0,
) -> float:
    """Length-weighted share of all lane length that has trail support (0 for no lanes)."""
    fractions = lane_support_fractions(
        lanes,
        trails,
        yaw_tolerance_deg=yaw_tolerance_deg,
        min_speed_mps=min_speed_mps,
        default_lane_width_m=default_lane_width_m,
        sample_step_m=sample_step_m,
        max_segment_m=max_segment_m,
    )
    lengths = np.array([polyline_length(lane.points) for lane in lanes])
    total = lengths.sum()
    return float((fractions * lengths).sum() / total) if total > 0 else 0.0
