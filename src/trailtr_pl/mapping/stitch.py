"""World-frame tile predictions of one block -> lane pieces owned by that block.

``stitch_block`` = score filter -> ``fusion.fuse_polylines`` (duplicates from overlapping tiles become
one lane) -> ``junctions.split_at_junctions`` (shared stretches cut where paths split or merge) -> clip to
the block's rectangle (so neighbouring blocks, stitched from overlapping inputs, own disjoint parts) ->
light simplification -> optionally, the trail-support filter: a piece stays only if trails drive at least
``min_support_fraction`` of its length in its direction, the rule that keeps an HD-map lane in the ground
truth (``data.support``). Where trails cross between lanes (lane changes on a busy road) a network can
draw lines across the lanes; no trail moves along such a line, so the filter removes it. The lane graph
over all blocks' pieces is built by ``lane_graph``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from shapely.geometry import LineString

from trailtr_pl.data.support import polyline_support_fractions
from trailtr_pl.geometry import clip_polylines_to_rect, polyline_length
from trailtr_pl.mapping.fusion import FusionSettings, fuse_polylines
from trailtr_pl.mapping.junctions import split_at_junctions


@dataclass(frozen=True)
class StitchSettings:
    score_threshold: float = 0.3
    fusion: FusionSettings = field(default_factory=FusionSettings)
    junction_tol_m: float = 2.0
    junction_min_cos: float = 0.5
    simplify_m: float = 0.05  # Douglas-Peucker tolerance of the output pieces
    min_piece_m: float = 0.05  # clipping can leave slivers shorter than this; they carry nothing
    # Trail-support filter (None: off). The radius and heading tolerance are the GT filter's defaults
    # (half a 3.5 m lane, 30 degrees), so a piece is kept by the rule that keeps an HD-map lane.
    min_support_fraction: float | None = None
    support_half_width_m: float = 1.75
    support_yaw_tolerance_deg: float = 30.0
    support_max_segment_m: float = 30.0  # longer segments are tracking gaps, as in the GT filter


def stitch_block(lines: Sequence[np.ndarray], scores: Sequence[float], *,
                 bounds: tuple[float, float, float, float] | None = None,
                 settings: StitchSettings = StitchSettings(),
                 segments: tuple[np.ndarray, np.ndarray] | None = None) -> list[np.ndarray]:
    """Lane pieces of one block from the predictions of every tile that overlaps it.

    Args:
        lines: N predicted polylines, (K_i, 2) world metres in driving order.
        scores: (N,) confidences; predictions below ``settings.score_threshold`` are dropped.
        bounds: (xmin, ymin, xmax, ymax) of the block; pieces are clipped to it. None: no clipping.
        segments: (S, 2) starts and (S, 2) ends of the moving trail segments around the block, needed
            when ``settings.min_support_fraction`` is set.
    Returns:
        The block's lane pieces, (K_j, 2) float64 each, in a deterministic order.
    """
    if settings.min_support_fraction is not None and segments is None:
        raise ValueError("stitch settings with min_support_fraction need the trail segments around the block")
    scores = np.asarray(scores, dtype=np.float64)
    kept = np.flatnonzero(scores >= settings.score_threshold)
    if len(kept) == 0:
        return []
    fused = fuse_polylines([np.asarray(lines[i], dtype=np.float64) for i in kept], scores[kept],
                           settings=settings.fusion)
    split = split_at_junctions([lane.points for lane in fused], tol_m=settings.junction_tol_m,
                               min_cos=settings.junction_min_cos)
    pieces = [piece for parts in split for piece in parts]
    if bounds is not None and pieces:
        xmin, ymin, xmax, ymax = bounds
        pieces = clip_polylines_to_rect(pieces, xmin=xmin, ymin=ymin, xmax=xmax, ymax=ymax).points
    pieces = [_simplify(p, settings.simplify_m) for p in pieces if polyline_length(p) >= settings.min_piece_m]
    if settings.min_support_fraction is None or not pieces:
        return pieces
    return [p for p, f in zip(pieces, piece_support(pieces, segments, settings), strict=True)
            if f >= settings.min_support_fraction]


def piece_support(pieces: Sequence[np.ndarray], segments: tuple[np.ndarray, np.ndarray],
                  settings: StitchSettings) -> np.ndarray:
    """(P,) share of each piece's length that trail segments ((S, 2) starts, (S, 2) ends) drive in its
    direction within ``settings.support_half_width_m``."""
    start, end = (np.asarray(a, dtype=np.float64).reshape(-1, 2) for a in segments)
    # As in the GT filter: a segment longer than the limit is a tracking gap, and one that does not move
    # (a moving row's speed comes from the speed column, so its displacement can be 0) has no direction.
    length = np.hypot(*(end - start).T)
    kept = (length > 0) & (length <= settings.support_max_segment_m)
    start, end = start[kept], end[kept]
    # Only segments that can reach a piece matter; the rest would just grow the search tree.
    points = np.concatenate(pieces)
    reach = settings.support_half_width_m + 1.0
    lo, hi = points.min(axis=0) - reach, points.max(axis=0) + reach
    near = np.all((np.maximum(start, end) >= lo) & (np.minimum(start, end) <= hi), axis=1)
    return polyline_support_fractions(pieces, np.full(len(pieces), settings.support_half_width_m),
                                      start[near], end[near], yaw_tolerance_deg=settings.support_yaw_tolerance_deg)


def _simplify(points: np.ndarray, tol_m: float) -> np.ndarray:
    if tol_m <= 0 or len(points) <= 2:
        return points
    simple = np.asarray(LineString(points).simplify(tol_m, preserve_topology=False).coords, dtype=np.float64)
    # Douglas-Peucker keeps both ends, which the lane graph relies on.
    return simple if len(simple) >= 2 else points[[0, -1]]
