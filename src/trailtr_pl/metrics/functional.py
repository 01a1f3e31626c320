"""Pure functions behind :class:`~trailtr_pl.metrics.centerline_ap.CenterlineAP` (MapTR Chamfer AP).

The protocol follows MapTR's evaluation (``map_utils/mean_ap.py``, ``tpfp.py``, ``tpfp_chamfer.py``):

1. every polyline is resampled by arc length to ``S`` points (:func:`resample_polylines`);
2. pair distance = Chamfer distance of the resampled points (:func:`chamfer_distance`), but only for
   pairs whose flat-capped, mitre-joined buffers of radius ``buffer_radius`` intersect; other pairs
   are at infinite distance (:func:`buffers_intersect`);
3. per tile, predictions in descending score each look at their nearest GT only and are a TP at
   threshold ``t`` if that distance is ``<= t`` (MapTR: similarity ``-d >= -t``) and the GT is still
   free (:func:`greedy_match`);
4. VOC "area" AP over the whole dataset (:func:`average_precision`).

Only pairs that can be a TP at the largest threshold matter: a pair further away than that can
neither be a TP nor be chosen as nearest over a pair that could. :func:`match_pairs` therefore
computes exact distances only for pairs that pass a cheap lower bound and reports every other pair as
``inf``; AP is identical to evaluating all pairs. It works on flat pair lists, so one call can serve all
tiles of a batch (:func:`all_pairs`), and :func:`greedy_match_pairs` matches them all at once;
:func:`match_distances` / :func:`greedy_match` are the dense one-tile forms.
"""

from __future__ import annotations

import torch
from torch import Tensor

_CHUNK_PAIRS = 32  # (pairs, S, S) float64 blocks of a few MB stay in cache; larger ones run ~2x slower
_BOUND_MARGIN = 1e-3


def resample_polylines(lines: Tensor, num_points: int) -> Tensor:
    """Resample polylines at ``num_points`` equally spaced arc lengths, ends included.

    Args:
        lines: (N, P, 2) vertices, P >= 2.
        num_points: S, the number of output points.

    Returns:
        (N, S, 2) points, same dtype and device. A zero-length polyline gives S copies of its first point,
        as shapely's ``interpolate`` does.
    """
    segments = lines[:, 1:] - lines[:, :-1]
    segment_lengths = segments.norm(dim=-1)
    cumulative = torch.cat([segment_lengths.new_zeros(lines.shape[0], 1), segment_lengths.cumsum(1)], dim=1)
    fractions = torch.linspace(0.0, 1.0, num_points, dtype=lines.dtype, device=lines.device)
    targets = fractions * cumulative[:, -1:]
    # right=True skips zero-length segments: the chosen segment starts at the last vertex <= target
    segment_index = (torch.searchsorted(cumulative, targets, right=True) - 1).clamp(0, lines.shape[1] - 2)
    start_arc = cumulative.gather(1, segment_index)
    length = segment_lengths.gather(1, segment_index)
    along = torch.where(length > 0, (targets - start_arc) / length.clamp_min(1e-300), torch.zeros_like(length))
    gather_index = segment_index.unsqueeze(-1).expand(-1, -1, 2)
    return lines.gather(1, gather_index) + along.unsqueeze(-1) * segments.gather(1, gather_index)


def points_in_mask(points: Tensor, mask: Tensor, resolution: float) -> Tensor:
    """Whether each point falls in a True cell of a tile-centred raster (``data.tiles`` convention).

    Args:
        points: (N, S, 2) tile-frame metres.
        mask: (H, W) bool; column j covers x in [-W*r/2 + j*r, ...), row i covers y in [-H*r/2 + i*r, ...).
        resolution: r, metres per cell.

    Returns:
        (N, S) bool; points outside the raster are outside the mask.
    """
    height, width = mask.shape
    column = torch.floor((points[..., 0] + width * resolution / 2) / resolution).long()
    row = torch.floor((points[..., 1] + height * resolution / 2) / resolution).long()
    on_raster = (column >= 0) & (column < width) & (row >= 0) & (row < height)
    cell_value = mask.to(points.device)[row.clamp(0, height - 1), column.clamp(0, width - 1)]
    return on_raster & cell_value


def _squared_distances(a: Tensor, b: Tensor) -> Tensor:
    """(K, S, S') squared distances between the points of paired (K, S, 2) and (K, S', 2) sets.

    Per coordinate, as (ax - bx)^2 + (ay - by)^2: for 2-D points this beats ``cdist`` (whose exact mode
    is a generic p-norm loop) and, unlike its matmul mode, has no cancellation error.
    """
    dx = a[..., 0].unsqueeze(2) - b[..., 0].unsqueeze(1)
    dy = a[..., 1].unsqueeze(2) - b[..., 1].unsqueeze(1)
    return dx.mul_(dx).addcmul_(dy, dy)


def chamfer_distance(pred: Tensor, gt: Tensor, pred_valid: Tensor | None = None,
                     gt_valid: Tensor | None = None) -> Tensor:
    """Chamfer distance of paired point sets: (mean_p min_q |p-q| + mean_q min_p |p-q|) / 2.

    Args:
        pred: (K, S, 2); gt: (K, S', 2).
        pred_valid, gt_valid: optional (K, S) / (K, S') bool; invalid points are left out of both means
            (each pair must keep at least one valid point on each side).

    Returns:
        (K,) distances.
    """
    return _chamfer_with_nearest(pred, gt, pred_valid, gt_valid)[0]


def _chamfer_with_nearest(pred: Tensor, gt: Tensor, pred_valid: Tensor | None,
                          gt_valid: Tensor | None) -> tuple[Tensor, Tensor, Tensor]:
    """:func:`chamfer_distance` plus each pred point's nearest gt point index (K, S) and vice versa (K, S')."""
    squared = _squared_distances(pred, gt)
    if pred_valid is not None and gt_valid is not None:
        inf = torch.tensor(float("inf"), dtype=squared.dtype, device=squared.device)
        squared = torch.where(pred_valid.unsqueeze(2) & gt_valid.unsqueeze(1), squared, inf)
    # sqrt is monotone and correctly rounded: sqrt of the min is the min of the sqrt, at 1/S of the cost
    pred_to_gt, pred_nearest = squared.min(2)
    gt_to_pred, gt_nearest = squared.min(1)
    pred_to_gt, gt_to_pred = pred_to_gt.sqrt_(), gt_to_pred.sqrt_()
    if pred_valid is None or gt_valid is None:
        return (pred_to_gt.mean(1) + gt_to_pred.mean(1)) / 2, pred_nearest, gt_nearest
    pred_mean = torch.where(pred_valid, pred_to_gt, 0.0).sum(1) / pred_valid.sum(1)
    gt_mean = torch.where(gt_valid, gt_to_pred, 0.0).sum(1) / gt_valid.sum(1)
    return (pred_mean + gt_mean) / 2, pred_nearest, gt_nearest


def mean_tangent_cosine(pred: Tensor, gt: Tensor) -> Tensor:
    """Mean cosine between the k-th segment directions of two equally resampled polylines.

    Args:
        pred, gt: (K, S, 2) resampled polylines (same S).

    Returns:
        (K,) mean over the S-1 segments; zero-length segments contribute 0.
    """
    pred_tangent = torch.nn.functional.normalize(pred[:, 1:] - pred[:, :-1], dim=-1)
    gt_tangent = torch.nn.functional.normalize(gt[:, 1:] - gt[:, :-1], dim=-1)
    return (pred_tangent * gt_tangent).sum(-1).mean(-1)


def _points_in_strips(points: Tensor, line: Tensor, nearest_vertex: Tensor, radius: float) -> Tensor:
    """(K,) whether a point of (K, S, 2) ``points`` lies in a flat-capped segment rectangle of (K, S', 2) ``line``.

    Only the two segments around each point's nearest vertex (K, S) are tried: enough to settle nearly
    every close pair at O(S) instead of O(S * S'); a miss only sends the pair to the exact test.
    """
    last_segment = line.shape[1] - 2
    inside = torch.zeros(points.shape[:2], dtype=torch.bool, device=points.device)
    for segment in ((nearest_vertex - 1).clamp(0, last_segment), nearest_vertex.clamp(max=last_segment)):
        index = segment.unsqueeze(-1).expand(-1, -1, 2)
        start, end = line.gather(1, index), line.gather(1, index + 1)
        # per coordinate: reductions over a size-2 dim cost far more than two multiplies
        dx, dy = (end - start).unbind(-1)
        ox, oy = (points - start).unbind(-1)
        squared_length = dx * dx + dy * dy
        along = (ox * dx + oy * dy) / squared_length.clamp_min(1e-300)
        ax, ay = ox - along * dx, oy - along * dy
        inside |= (along >= 0) & (along <= 1) & (squared_length > 0) & (ax * ax + ay * ay <= radius * radius)
    return inside.any(1)


def buffers_intersect(pred: Tensor, gt: Tensor, radius: float, pred_nearest: Tensor | None = None,
                      gt_nearest: Tensor | None = None) -> Tensor:
    """Whether MapTR's buffers (flat caps, mitre joins, radius ``radius``) of paired polylines intersect.

    A sample point of one polyline inside a segment rectangle of the other proves an intersection;
    this settles nearly all close pairs in torch. The remaining pairs (e.g. short lines end to end) are
    decided exactly with shapely. Zero-length polylines have an empty buffer and never intersect.

    Args:
        pred, gt: (K, S, 2) resampled polylines.
        pred_nearest, gt_nearest: optional (K, S) index of each point's nearest point on the other
            polyline (any index is correct, a nearer one decides more pairs without shapely).

    Returns:
        (K,) bool.
    """
    has_length = ((pred[:, 1:] - pred[:, :-1]).norm(dim=-1).sum(1) > 0) & (
        (gt[:, 1:] - gt[:, :-1]).norm(dim=-1).sum(1) > 0)
    if pred_nearest is None or gt_nearest is None:
        _, pred_nearest, gt_nearest = _chamfer_with_nearest(pred, gt, None, None)
    intersect = _points_in_strips(gt, pred, gt_nearest, radius) | _points_in_strips(pred, gt, pred_nearest, radius)
    undecided = (has_length & ~intersect).nonzero().flatten()
    if undecided.numel():
        import shapely

        def buffered(lines: Tensor):
            return shapely.buffer(shapely.linestrings(lines.detach().cpu().double().numpy()), radius,
                                  cap_style="flat", join_style="mitre")

        exact = shapely.intersects(buffered(pred[undecided]), buffered(gt[undecided]))
        intersect[undecided] = torch.as_tensor(exact, device=pred.device)
    return intersect & has_length


def _coarse_chamfer_lower_bound(pred: Tensor, gt: Tensor, pred_index: Tensor, gt_index: Tensor,
                                step: int) -> Tensor:
    """(K,) lower bound of the Chamfer distance of pairs (pred[pred_index], gt[gt_index]) from every step-th point.

    pred: (N, S, 2), gt: (M, S, 2), indices: (K,). Each fine point is within ``h * c`` of its nearest
    coarse point (triangle inequality along the resampled points), ``h`` the largest index gap and ``c``
    the longest chord; distance to a point set is 1-Lipschitz, so the coarse Chamfer (fine points
    weighted by their coarse stand-in) minus both lines' ``h * c`` cannot exceed the exact one.
    """
    num_points = pred.shape[1]
    coarse_index = torch.unique(torch.cat([torch.arange(0, num_points, step), torch.tensor([num_points - 1])]))
    gap = (torch.arange(num_points).unsqueeze(1) - coarse_index.unsqueeze(0)).abs()
    max_gap = gap.amin(1).max().item()
    weight = torch.bincount(gap.argmin(1), minlength=len(coarse_index)).to(pred.device, torch.float32) / num_points

    def slack(lines: Tensor) -> Tensor:
        return (lines[:, 1:] - lines[:, :-1]).norm(dim=-1).amax(1) * max_gap

    coarse_index = coarse_index.to(pred.device)
    # float32 is ~2x faster; its error (~1e-7 relative) is covered by the caller's margin. Coordinates are
    # taken relative to each pair's own origin (its GT's first point) in float64 first, so the float32
    # values are pair-sized whatever the frame: UTM-sized coordinates (5e5 m) would otherwise round by
    # centimetres and prune true matches near the threshold. Pairs go last, (2, C, K): with only
    # C ~ 6-34 coarse points, a pair-major layout would leave the elementwise kernels running over
    # tiny inner dimensions.
    origin = gt[gt_index, 0].T.unsqueeze(1)  # (2, 1, K) float64

    def coordinates(lines: Tensor, index: Tensor) -> Tensor:
        # row gather, then one transposing copy: far cheaper than gathering along the last dim
        coarse = lines[:, coarse_index].transpose(1, 2).reshape(len(lines), -1)
        relative = coarse.index_select(0, index).T.contiguous().view(2, len(coarse_index), -1)
        return relative.sub_(origin).float()

    pred_x, pred_y = coordinates(pred, pred_index)
    gt_x, gt_y = coordinates(gt, gt_index)
    dx = pred_x.unsqueeze(1) - gt_x.unsqueeze(0)
    dy = pred_y.unsqueeze(1) - gt_y.unsqueeze(0)
    squared = dx.mul_(dx).addcmul_(dy, dy)
    weight = weight.unsqueeze(1)
    pred_to_gt = (squared.amin(1).sqrt_() * weight).sum(0)
    gt_to_pred = (squared.amin(0).sqrt_() * weight).sum(0)
    return (pred_to_gt + gt_to_pred).to(pred.dtype) / 2 - slack(pred)[pred_index] - slack(gt)[gt_index]


def all_pairs(pred_counts: Tensor, gt_counts: Tensor) -> tuple[Tensor, Tensor]:
    """Every (prediction, GT) pair of the same tile, as global row indices into the tiles' concatenation.

    Args:
        pred_counts, gt_counts: (B,) long, N_b predictions and M_b GT polylines of tile b.

    Returns:
        (K,) pred and (K,) gt indices, K = sum_b N_b * M_b, tile by tile, row-major within a tile.
    """
    pair_counts = pred_counts * gt_counts
    tile = torch.repeat_interleave(torch.arange(len(pair_counts), device=pair_counts.device), pair_counts)
    first_pair = pair_counts.cumsum(0) - pair_counts
    local = torch.arange(tile.numel(), device=tile.device) - first_pair[tile]
    num_gt = gt_counts[tile]
    pred_offset = (pred_counts.cumsum(0) - pred_counts)[tile]
    gt_offset = (gt_counts.cumsum(0) - gt_counts)[tile]
    return pred_offset + torch.div(local, num_gt, rounding_mode="floor"), gt_offset + local % num_gt


def _bbox(points: Tensor, valid: Tensor) -> tuple[Tensor, Tensor]:
    """(N, 2) low and high corners of the valid points of (N, S, 2) ``points``."""
    inf = torch.tensor(float("inf"), dtype=points.dtype, device=points.device)
    return (torch.where(valid.unsqueeze(-1), points, inf).amin(1),
            torch.where(valid.unsqueeze(-1), points, -inf).amax(1))


def _exact_chamfer_pairs(pred: Tensor, gt: Tensor, pred_index: Tensor, gt_index: Tensor,
                         pred_valid: Tensor | None, gt_valid: Tensor | None) -> tuple[Tensor, Tensor, Tensor]:
    """:func:`_chamfer_with_nearest` of pairs (pred[pred_index], gt[gt_index]) in blocks of bounded memory."""
    masked = pred_valid is not None
    chunks = []
    for start in range(0, pred_index.numel(), _CHUNK_PAIRS):
        i, j = pred_index[start:start + _CHUNK_PAIRS], gt_index[start:start + _CHUNK_PAIRS]
        chunks.append(_chamfer_with_nearest(pred[i], gt[j], pred_valid[i] if masked else None,
                                            gt_valid[j] if masked else None))
    if not chunks:
        empty = pred_index.new_zeros(0, pred.shape[1])
        return pred.new_zeros(0), empty, empty
    return tuple(torch.cat(parts) for parts in zip(*chunks, strict=True))


def match_pairs(pred: Tensor, gt: Tensor, pred_index: Tensor, gt_index: Tensor, max_distance: float,
                buffer_radius: float | None = 2.0, directed: bool = False, pred_valid: Tensor | None = None,
                gt_valid: Tensor | None = None,
                coarse_steps: tuple[int, ...] = (20, 7, 3)) -> tuple[Tensor, Tensor, Tensor, Tensor | None]:
    """The candidate pairs that can matter for matching, with their exact distances.

    Works on any pair list, e.g. all pairs of many tiles at once (:func:`all_pairs`): every step is a
    per-pair computation, so batching tiles changes no value.

    Args:
        pred: (N, S, 2), gt: (M, S, 2) resampled polylines.
        pred_index, gt_index: (K,) candidate pairs (rows of ``pred`` and ``gt``).
        max_distance: the largest threshold; pairs further away are dropped.
        buffer_radius: MapTR's buffer pre-filter (2 m); ``None`` compares Chamfer distances only.
            With masks, the buffers are of the full polylines.
        directed: also return which kept pairs have a :func:`mean_tangent_cosine` ``> 0``.
        pred_valid, gt_valid: optional (N, S) / (M, S) bool masks for masked Chamfer; each polyline must
            keep at least one valid point.
        coarse_steps: coarse sampling steps of the successive lower bounds that prune far pairs.

    Returns:
        (K',) pred indices, (K',) gt indices and (K',) distances of the kept pairs (a subsequence of the
        input pairs: distance ``<= max_distance`` and buffers intersect), and, if ``directed``, a (K',) bool
        "directions agree" flag (else None). Every dropped pair is at distance ``inf`` for matching.
    """
    masked = pred_valid is not None
    if masked:
        pred_low, pred_high = _bbox(pred, pred_valid)
        gt_low, gt_high = _bbox(gt, gt_valid)
        gap = torch.maximum(pred_low[pred_index] - gt_high[gt_index], gt_low[gt_index] - pred_high[pred_index])
        close = gap.clamp_min(0).norm(dim=-1) <= max_distance
        pred_index, gt_index = pred_index[close], gt_index[close]
    else:
        # a very coarse bound drops most pairs cheaply, a finer one most of the rest
        for step in coarse_steps:
            if pred_index.numel() == 0:
                break
            lower_bound = _coarse_chamfer_lower_bound(pred, gt, pred_index, gt_index, step)
            # the margin absorbs the float32 rounding of the bound (relative 1e-7 of pair-relative coordinates)
            close = lower_bound <= max_distance + _BOUND_MARGIN
            pred_index, gt_index = pred_index[close], gt_index[close]
    distance, pred_nearest, gt_nearest = _exact_chamfer_pairs(pred, gt, pred_index, gt_index, pred_valid, gt_valid)
    close = distance <= max_distance
    pred_index, gt_index, distance = pred_index[close], gt_index[close], distance[close]
    if buffer_radius is not None and distance.numel():
        keep = buffers_intersect(pred[pred_index], gt[gt_index], buffer_radius, pred_nearest[close],
                                 gt_nearest[close])
        pred_index, gt_index, distance = pred_index[keep], gt_index[keep], distance[keep]
    aligned = None
    if directed:
        aligned = mean_tangent_cosine(pred[pred_index], gt[gt_index]) > 0
    return pred_index, gt_index, distance, aligned


def match_distances(pred: Tensor, gt: Tensor, max_distance: float, buffer_radius: float | None = 2.0,
                    directed: bool = False, pred_valid: Tensor | None = None,
                    gt_valid: Tensor | None = None,
                    coarse_steps: tuple[int, ...] = (20, 7, 3)) -> tuple[Tensor, Tensor | None]:
    """Dense pair distances of one tile used for matching, exact wherever they can matter.

    Args:
        pred: (N, S, 2), gt: (M, S, 2) resampled polylines of one tile.
        max_distance, buffer_radius, pred_valid, gt_valid, coarse_steps: as in :func:`match_pairs`.
        directed: also return distances where pairs whose :func:`mean_tangent_cosine` is ``<= 0`` are ``inf``.

    Returns:
        (N, M) distances and, if ``directed``, (N, M) direction-aware distances (else None); pairs that
        cannot matter (further than ``max_distance``, disjoint buffers) are ``inf``.
    """
    plain = pred.new_full((pred.shape[0], gt.shape[0]), float("inf"))
    aligned = plain.clone() if directed else None
    if plain.numel() == 0:
        return plain, aligned
    pred_index, gt_index = torch.ones_like(plain, dtype=torch.bool).nonzero(as_tuple=True)
    pred_index, gt_index, distance, agree = match_pairs(pred, gt, pred_index, gt_index, max_distance,
                                                        buffer_radius, directed, pred_valid, gt_valid,
                                                        coarse_steps)
    plain[pred_index, gt_index] = distance
    if directed:
        aligned[pred_index[agree], gt_index[agree]] = distance[agree]
    return plain, aligned


def greedy_match_pairs(num_pred: int, pred_index: Tensor, gt_index: Tensor, distance: Tensor, scores: Tensor,
                       thresholds: Tensor) -> Tensor:
    """:func:`greedy_match` of many tiles at once, from the sparse list of finite-distance pairs.

    GT indices are global (a GT belongs to one tile), so predictions of different tiles never compete
    for a GT, and one dataset-wide stable score order is a valid visiting order within every tile.

    Args:
        num_pred: N, the number of predictions over all tiles.
        pred_index, gt_index: (K,) pairs (rows into the tiles' concatenations); absent pairs are at ``inf``.
        distance: (K,) their distances.
        scores: (N,).
        thresholds: (T,).

    Returns:
        (N, T) bool TP flags.
    """
    num_thresholds = len(thresholds)
    if num_pred == 0 or pred_index.numel() == 0:
        return torch.zeros(num_pred, num_thresholds, dtype=torch.bool, device=scores.device)
    nearest_distance = distance.new_full((num_pred,), float("inf")).scatter_reduce(
        0, pred_index, distance, reduce="amin")
    # ties: lowest GT index, as the dense argmin of greedy_match
    is_nearest = distance == nearest_distance[pred_index]
    num_gt = int(gt_index.max()) + 1
    nearest_gt = gt_index.new_full((num_pred,), num_gt).scatter_reduce(
        0, pred_index[is_nearest], gt_index[is_nearest], reduce="amin")
    order = torch.sort(scores, descending=True, stable=True).indices
    rank = torch.empty_like(order)
    rank[order] = torch.arange(num_pred, device=order.device)
    qualifies = nearest_distance.unsqueeze(1) <= thresholds.to(distance).unsqueeze(0)
    # predictions without a candidate point at the extra slot num_gt, which never qualifies
    gt_key = nearest_gt.unsqueeze(1) + (num_gt + 1) * torch.arange(num_thresholds, device=distance.device)
    rank_if_qualifies = torch.where(qualifies, rank.unsqueeze(1), num_pred)
    first_rank = torch.full(((num_gt + 1) * num_thresholds,), num_pred, dtype=rank.dtype, device=rank.device)
    first_rank.scatter_reduce_(0, gt_key.flatten(), rank_if_qualifies.flatten(), reduce="amin")
    return qualifies & (rank.unsqueeze(1) == first_rank[gt_key])


def greedy_match(distances: Tensor, scores: Tensor, thresholds: Tensor) -> Tensor:
    """MapTR's per-tile greedy assignment, vectorised.

    Predictions are visited in descending score (ties: input order). Each looks only at its nearest GT
    (lowest distance, ties: lowest GT index) and is a TP iff that distance is ``<= threshold`` and no
    earlier prediction took that GT. Since only TPs take GTs, a prediction is a TP iff it qualifies and
    is the first qualifying prediction of its nearest GT.

    Args:
        distances: (N, M), ``inf`` for impossible pairs.
        scores: (N,).
        thresholds: (T,).

    Returns:
        (N, T) bool TP flags; the other predictions are FPs.
    """
    num_pred, num_gt = distances.shape
    if num_gt == 0 or num_pred == 0:
        return torch.zeros(num_pred, len(thresholds), dtype=torch.bool, device=distances.device)
    nearest_distance, nearest_gt = distances.min(1)
    order = torch.sort(scores, descending=True, stable=True).indices
    rank = torch.empty_like(order)
    rank[order] = torch.arange(num_pred, device=order.device)
    qualifies = nearest_distance.unsqueeze(1) <= thresholds.to(distances).unsqueeze(0)
    gt_key = nearest_gt.unsqueeze(1) + num_gt * torch.arange(len(thresholds), device=distances.device)
    rank_if_qualifies = torch.where(qualifies, rank.unsqueeze(1), num_pred)
    first_rank = torch.full((num_gt * len(thresholds),), num_pred, dtype=rank.dtype, device=rank.device)
    first_rank.scatter_reduce_(0, gt_key.flatten(), rank_if_qualifies.flatten(), reduce="amin")
    return qualifies & (rank.unsqueeze(1) == first_rank[gt_key])


def average_precision(scores: Tensor, true_positive: Tensor, num_gt: Tensor | int) -> Tensor:
    """VOC "area" AP (MapTR's ``average_precision(mode='area')``) per threshold over the whole dataset.

    Args:
        scores: (D,) scores of all predictions.
        true_positive: (D, T) bool; every prediction that is not a TP is an FP.
        num_gt: total number of GT polylines.

    Returns:
        (T,) float64 AP; 0 when there is no GT or no prediction (recall stays 0).
    """
    order = torch.sort(scores, descending=True, stable=True).indices
    tp = true_positive[order].double().cumsum(0)
    fp = (~true_positive[order]).double().cumsum(0)
    eps = torch.finfo(torch.float32).eps
    num_gt = torch.as_tensor(num_gt, dtype=torch.float64, device=tp.device)
    recall = tp / num_gt.clamp_min(eps)
    precision = tp / (tp + fp).clamp_min(eps)
    zeros = recall.new_zeros(1, recall.shape[1])
    recall = torch.cat([zeros, recall, zeros + 1])
    precision = torch.cat([zeros, precision, zeros])
    envelope = precision.flip(0).cummax(0).values.flip(0)
    # equal consecutive recalls contribute exactly 0, matching MapTR's sum over recall changes only
    return ((recall[1:] - recall[:-1]) * envelope[1:]).sum(0)
