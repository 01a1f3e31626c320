"""Whole-map quality of a predicted lane graph against a ground-truth one (both lists of ``Lane``).

Geometry (length-weighted, in the spirit of TOPO/APLS-style length precision/recall):
    Both maps are sampled every ``step_m`` along their lanes. A sample of map X is *matched* when a lane
    of map Y passes within ``tol_m`` of it with a direction within ``max_angle_deg`` of the sample's
    (distance to Y's lanes densified at ``step_m / 5``). Precision = matched predicted length / predicted
    length; recall = matched GT length / GT length; F1 their harmonic mean.

Topology (successor pairs preserved through matched pieces):
    For a link A -> B of map X, let a be the Y lane matched by A's last matched sample within
    ``end_window_m`` of A's end, and b the Y lane matched by B's first matched sample within
    ``end_window_m`` of B's start. The link is *preserved* when both exist and b is a or is reachable
    from a along Y's successor links through intermediate lanes of total length at most ``slack_m``
    (one map may cut a lane where the other does not). Topology precision = preserved predicted links
    / predicted links (X = prediction, Y = GT); topology recall = preserved GT links / GT links
    (X = GT, Y = prediction). A map without links gives NaN for its side.

Beyond the GT map: predicted length farther than ``unmapped_m`` from every GT lane, whatever its
direction. An HD map is drawn over a limited area (Argoverse 2's forecasting maps are cropped boxes) and
leaves out parking lots and driveways, so such length is judged against no map at all. It counts in
precision like any other unmatched length; ``precision_mapped`` is the precision without it, so a report
can tell lines off a mapped lane from lines where the map has nothing.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from trailtr_pl.format import Lane
from trailtr_pl.geometry import polyline_length, sample_polylines


@dataclass(frozen=True)
class MapMetricSettings:
    tol_m: float = 1.0
    max_angle_deg: float = 45.0
    step_m: float = 0.5
    end_window_m: float = 3.0
    slack_m: float = 5.0
    neighbours: int = 16  # nearest reference samples examined per sample
    unmapped_m: float = 5.0  # more than a lane width beyond every GT lane: where the GT map has none

    def __post_init__(self) -> None:
        # A matched sample lies within tol_m of a GT lane; it must never count as beyond the map.
        if self.unmapped_m < self.tol_m:
            raise ValueError(f"unmapped_m={self.unmapped_m} is below tol_m={self.tol_m}")


@dataclass(frozen=True)
class SampleMatch:
    """Samples of one map against the other; arrays have one entry per sample."""

    owner: np.ndarray  # (T,) lane index in the sampled map
    xy: np.ndarray  # (T, 2) sample position
    arc: np.ndarray  # (T,) arc length of the sample along its lane
    weight: np.ndarray  # (T,) length the sample stands for
    matched_lane: np.ndarray  # (T,) index of the matched lane in the other map, -1 if unmatched
    unmapped: np.ndarray  # (T,) bool: farther than unmapped_m from every lane of the other map, any direction


def match_samples(lanes: Sequence[Lane], reference: Sequence[Lane], *,
                  settings: MapMetricSettings = MapMetricSettings()) -> SampleMatch:
    """Match every sample of ``lanes`` to the nearest direction-agreeing lane of ``reference``."""
    samples = sample_polylines([lane.points for lane in lanes], settings.step_m)
    starts = np.r_[0, np.flatnonzero(np.diff(samples.owner)) + 1] if len(samples.owner) else np.zeros(0, int)
    cumulative = np.cumsum(samples.weight)
    lane_offset = np.zeros(len(samples.weight))
    if len(starts):
        first_cum = cumulative[starts] - samples.weight[starts]
        lane_offset = np.repeat(first_cum, np.diff(np.r_[starts, len(samples.weight)]))
    arc = cumulative - lane_offset - samples.weight / 2
    matched = np.full(len(samples.weight), -1, dtype=np.int64)
    unmapped = np.full(len(samples.weight), not reference)
    if reference and len(samples.weight):
        ref = sample_polylines([lane.points for lane in reference], settings.step_m / 5)
        tree = cKDTree(ref.xy)
        unmapped = ~np.isfinite(tree.query(samples.xy, distance_upper_bound=settings.unmapped_m)[0])
        k = min(settings.neighbours, len(ref.owner))
        distance, index = tree.query(samples.xy, k=k, distance_upper_bound=settings.tol_m)
        distance, index = distance.reshape(len(samples.xy), k), index.reshape(len(samples.xy), k)
        found = np.isfinite(distance)
        safe = np.where(found, index, 0)
        cos = np.cos(samples.heading[:, None] - ref.heading[safe])
        ok = found & (cos >= np.cos(np.radians(settings.max_angle_deg)))
        best = np.argmin(np.where(ok, distance, np.inf), axis=1)
        rows = np.arange(len(samples.xy))
        hit = ok[rows, best]
        matched[hit] = ref.owner[safe[rows, best]][hit]
    return SampleMatch(samples.owner, samples.xy, arc, samples.weight, matched, unmapped)


def _preserved_links(lanes: Sequence[Lane], reference: Sequence[Lane], match: SampleMatch,
                     settings: MapMetricSettings) -> tuple[int, int]:
    """(preserved, total) successor links of ``lanes`` judged against ``reference``."""
    index = {lane.id: i for i, lane in enumerate(lanes)}
    lengths = np.array([polyline_length(lane.points) for lane in lanes])
    end_match = np.full(len(lanes), -1, dtype=np.int64)
    start_match = np.full(len(lanes), -1, dtype=np.int64)
    hit = match.matched_lane >= 0
    # Samples are in lane then arc order: the last (first) assignment per lane wins below.
    near_end = hit & (match.arc >= lengths[match.owner] - settings.end_window_m)
    end_match[match.owner[near_end]] = match.matched_lane[near_end]
    near_start = np.flatnonzero(hit & (match.arc <= settings.end_window_m))[::-1]
    start_match[match.owner[near_start]] = match.matched_lane[near_start]
    ref_index = {lane.id: i for i, lane in enumerate(reference)}
    ref_successors = [[ref_index[s] for s in lane.successors if s in ref_index] for lane in reference]
    ref_lengths = [polyline_length(lane.points) for lane in reference]
    preserved = total = 0
    for i, lane in enumerate(lanes):
        for successor in lane.successors:
            total += 1
            a, b = end_match[i], start_match[index[successor]]
            if a >= 0 and b >= 0 and _reachable(a, b, ref_successors, ref_lengths, settings.slack_m):
                preserved += 1
    return preserved, total


def _reachable(a: int, b: int, successors: list[list[int]], lengths: list[float], slack_m: float) -> bool:
    """Whether b is a, or follows a through intermediate lanes of total length <= slack_m (Dijkstra)."""
    if a == b:
        return True
    best = {a: 0.0}
    heap = [(0.0, a)]
    while heap:
        cost, node = heapq.heappop(heap)
        if cost > best.get(node, np.inf):
            continue
        for nxt in successors[node]:
            if nxt == b:
                return True
            step = cost + lengths[nxt]
            if step <= slack_m and step < best.get(nxt, np.inf):
                best[nxt] = step
                heapq.heappush(heap, (step, nxt))
    return False


def map_metrics(pred: Sequence[Lane], gt: Sequence[Lane], *,
                settings: MapMetricSettings = MapMetricSettings()) -> dict[str, float]:
    """Geometric and topological precision/recall/F1 (module docstring) plus lengths and link counts."""
    return map_metrics_and_matches(pred, gt, settings=settings)[0]


def map_metrics_and_matches(pred: Sequence[Lane], gt: Sequence[Lane], *, settings: MapMetricSettings = MapMetricSettings()
                            ) -> tuple[dict[str, float], SampleMatch, SampleMatch]:
    """``map_metrics`` with the sample matches behind it: (scores, prediction against GT, GT against
    prediction), for a bootstrap of the lengths (``metrics.bootstrap.MapSamples``)."""
    pred_match = match_samples(pred, gt, settings=settings)
    gt_match = match_samples(gt, pred, settings=settings)
    pred_km = float(pred_match.weight.sum()) / 1000
    gt_km = float(gt_match.weight.sum()) / 1000
    precision = _share(pred_match.weight[pred_match.matched_lane >= 0].sum(), pred_match.weight.sum())
    recall = _share(gt_match.weight[gt_match.matched_lane >= 0].sum(), gt_match.weight.sum())
    topo_p_hits, pred_links = _preserved_links(pred, gt, pred_match, settings)
    topo_r_hits, gt_links = _preserved_links(gt, pred, gt_match, settings)
    topo_p = topo_p_hits / pred_links if pred_links else float("nan")
    topo_r = topo_r_hits / gt_links if gt_links else float("nan")
    matched = pred_match.weight[pred_match.matched_lane >= 0].sum()
    scores = {"precision": precision, "recall": recall, "f1": f1_score(precision, recall),
            "topo_precision": topo_p, "topo_recall": topo_r, "topo_f1": f1_score(topo_p, topo_r),
            "pred_km": pred_km, "gt_km": gt_km, "pred_lanes": float(len(pred)), "gt_lanes": float(len(gt)),
            "pred_links": float(pred_links), "gt_links": float(gt_links),
            "pred_km_unmapped": float(pred_match.weight[pred_match.unmapped].sum()) / 1000,
            "precision_mapped": _share(matched, pred_match.weight[~pred_match.unmapped].sum())}
    return scores, pred_match, gt_match


def _share(part: float, whole: float) -> float:
    return float(part) / float(whole) if whole > 0 else 0.0


def f1_score(precision: float, recall: float) -> float:
    if not (np.isfinite(precision) and np.isfinite(recall)):
        return float("nan")
    return 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
