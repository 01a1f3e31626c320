"""Centerline Chamfer AP (MapTR protocol) with direction-aware and trail-area-masked variants."""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import torch
from torch import Tensor
from torchmetrics import Metric
from torchmetrics.utilities import dim_zero_cat

from trailtr_pl.metrics.bootstrap import TileDecisions
from trailtr_pl.metrics.functional import (
    all_pairs,
    average_precision,
    greedy_match_pairs,
    match_pairs,
    points_in_mask,
    resample_polylines,
)


class CenterlineAP(Metric):
    """MapTR's Chamfer AP of directed lane centerlines, averaged over distance thresholds.

    ``update(preds, targets)`` takes one entry per tile, coordinates in tile-frame metres:

    - ``preds[b] = {"lines": (N, P, 2), "scores": (N,)}``; constant scores are fine: ties are broken by
      input order (stable sorts, per tile and over the dataset; under DDP, dataset-wide ties follow the
      gather order: rank 0's tiles first);
    - ``targets[b] = {"lines": (M, P', 2)}``, plus ``"mask": (H, W) bool`` when ``use_mask``: the trail area,
      a tile-centred raster with ``mask_resolution`` metres per cell (row 0 = lowest y, see ``data.tiles``;
      required with ``use_mask``: the grid's ``resolution_m``, there is no default).

    Polylines are resampled by arc length to ``num_sample_points`` (also predictions that already have
    that many points, unlike MapTR, which keeps those as they are). Pair distance is the Chamfer
    distance, ``inf`` unless the pair's flat-capped ``buffer_radius`` buffers intersect (MapTR's
    pre-filter; ``None`` disables it). Per tile, predictions in descending score each take their
    nearest GT if the distance is ``<= threshold`` and the GT is still free, else they are FPs (also when
    a further GT would qualify). AP is VOC "area" AP over the dataset; it is 0 without any GT or
    prediction (recall 0), as in MapTR.

    Variants, computed in the same pass:

    - directed (``directed=True``): before choosing the nearest GT, pairs whose mean cosine between
      tangents at equal arc-length positions is ``<= 0`` get distance ``inf``; a reversed prediction is an FP.
    - masked (``use_mask=True``): sample points outside the trail mask are dropped from both Chamfer means
      (the buffer pre-filter still uses the full polylines); a GT without a point inside does not exist
      (not counted in ``num_gt_masked``), a prediction without a point inside is dropped (neither TP nor FP).

    - oracle ranking (``oracle=True``): the same predictions and matching, but ranked by their true
      distance to the nearest GT (closest first; predictions without a GT within the largest threshold
      last, in score order) instead of by score: ``AP_oracle`` is the AP a perfect score head would give
      these lines, so ``AP_oracle - AP`` is what ranking loses and ``100 - AP_oracle`` what geometry does.

    ``compute()`` returns float64 scalars: ``AP`` (mean over thresholds), ``AP@{t}`` per threshold (``t`` as
    ``str(float(t))``, e.g. ``AP@0.5``, ``AP@1.0``), ``num_gt``, ``num_pred``; with ``directed`` also
    ``AP_directed`` and ``AP_directed@{t}``; with ``use_mask`` also ``AP_masked``, ``AP_masked@{t}``,
    ``num_gt_masked``, ``num_pred_masked``; with ``oracle`` also ``AP_oracle`` and ``AP_oracle@{t}``.

    Per-tile TP/FP decisions are made in ``update``, so states are flat lists (``cat``) and counts (``sum``).
    The predictions and GT lines of each tile are counted too, so ``tile_decisions()`` can hand the
    decisions with their tiles to a bootstrap (``metrics.bootstrap``).
    """

    higher_is_better = True
    full_state_update = False
    is_differentiable = False

    def __init__(self, thresholds: Sequence[float] = (0.5, 1.0, 1.5), num_sample_points: int = 100,
                 directed: bool = True, use_mask: bool = False, mask_resolution: float | None = None,
                 buffer_radius: float | None = 2.0, oracle: bool = False, **kwargs) -> None:
        super().__init__(**kwargs)
        thresholds = tuple(thresholds)
        if not thresholds or not all(isinstance(t, int | float) and math.isfinite(t) and t > 0 for t in thresholds):
            raise ValueError(f"thresholds must be a non-empty sequence of positive finite metres, got {thresholds!r}")
        if len(set(thresholds)) != len(thresholds):
            raise ValueError(f"thresholds must be distinct, got {thresholds!r}")
        if isinstance(num_sample_points, bool) or not isinstance(num_sample_points, int) or num_sample_points < 2:
            raise ValueError(f"num_sample_points must be an integer >= 2, got {num_sample_points!r}")
        if use_mask and mask_resolution is None:
            raise ValueError("mask_resolution (the grid's cell size in metres) is required with use_mask")
        if mask_resolution is not None and not (isinstance(mask_resolution, int | float)
                                                and math.isfinite(mask_resolution) and mask_resolution > 0):
            raise ValueError(f"mask_resolution must be a positive number of metres, got {mask_resolution!r}")
        if buffer_radius is not None and not (isinstance(buffer_radius, int | float) and buffer_radius > 0):
            raise ValueError(f"buffer_radius must be None or positive metres, got {buffer_radius!r}")
        self.thresholds = thresholds
        self.num_sample_points = num_sample_points
        self.directed = directed
        self.use_mask = use_mask
        self.mask_resolution = None if mask_resolution is None else float(mask_resolution)
        self.buffer_radius = None if buffer_radius is None else float(buffer_radius)
        self.oracle = oracle

        self.add_state("scores", default=[], dist_reduce_fx="cat")
        self.add_state("tp", default=[], dist_reduce_fx="cat")
        self.add_state("num_gt", default=torch.tensor(0, dtype=torch.long), dist_reduce_fx="sum")
        self.add_state("tile_pred_counts", default=[], dist_reduce_fx="cat")
        self.add_state("tile_gt_counts", default=[], dist_reduce_fx="cat")
        if directed:
            self.add_state("tp_directed", default=[], dist_reduce_fx="cat")
        if oracle:
            self.add_state("oracle_scores", default=[], dist_reduce_fx="cat")
            self.add_state("tp_oracle", default=[], dist_reduce_fx="cat")
        if use_mask:
            self.add_state("masked_scores", default=[], dist_reduce_fx="cat")
            self.add_state("masked_tp", default=[], dist_reduce_fx="cat")
            self.add_state("masked_num_gt", default=torch.tensor(0, dtype=torch.long), dist_reduce_fx="sum")

    def _checked_lines(self, lines: Tensor, what: str) -> Tensor:
        lines = torch.as_tensor(lines)
        if lines.ndim != 3 or lines.shape[-1] != 2 or lines.shape[1] < 2:
            raise ValueError(f"{what} must have shape (N, P, 2) with P >= 2, got {tuple(lines.shape)}")
        _check_finite(lines, what, "line, point, coordinate")
        return lines.to(self.device, torch.float64)

    def _resampled(self, tiles: list[Tensor]) -> Tensor:
        """(sum N_b, S, 2): the tiles' (N_b, P_b, 2) lines resampled, concatenated in tile order.

        Tiles are grouped by vertex count P_b, so the resampling runs once per distinct P_b, not per tile.
        """
        counts = [len(lines) for lines in tiles]
        out = torch.empty(sum(counts), self.num_sample_points, 2, dtype=torch.float64, device=self.device)
        first_rows = [0, *itertools.accumulate(counts)]
        groups: dict[int, list[int]] = {}
        for b, lines in enumerate(tiles):
            if counts[b]:
                groups.setdefault(lines.shape[1], []).append(b)
        for members in groups.values():
            rows = torch.cat([torch.arange(first_rows[b], first_rows[b + 1], device=self.device) for b in members])
            out[rows] = resample_polylines(torch.cat([tiles[b] for b in members]), self.num_sample_points)
        return out

    def update(self, preds: Sequence[dict[str, Tensor]], targets: Sequence[dict[str, Tensor]]) -> None:
        """Match each tile's predictions; see the class docstring for the entry formats.

        All tiles of one call are resampled, pruned, measured and matched together (every step is per
        pair, or per GT of one tile), so the result equals tile-by-tile evaluation.
        """
        if len(preds) != len(targets):
            raise ValueError(f"preds and targets must have one entry per tile, got {len(preds)} and {len(targets)}")
        if not preds:
            return
        thresholds = torch.tensor(self.thresholds, dtype=torch.float64, device=self.device)
        pred_tiles, gt_tiles, score_tiles = [], [], []
        for b, (pred, target) in enumerate(zip(preds, targets, strict=True)):
            pred_tiles.append(self._checked_lines(pred["lines"], f'preds[{b}]["lines"]'))
            score_tiles.append(torch.as_tensor(pred["scores"]).to(self.device, torch.float64).flatten())
            if score_tiles[-1].numel() != pred_tiles[-1].shape[0]:
                raise ValueError(f'preds[{b}]["scores"]: got {score_tiles[-1].numel()} scores for '
                                 f"{pred_tiles[-1].shape[0]} predicted lines")
            _check_finite(score_tiles[-1], f'preds[{b}]["scores"]', "line")
            gt_tiles.append(self._checked_lines(target["lines"], f'targets[{b}]["lines"]'))
            if self.use_mask:
                _checked_mask(target)
        pred_lines, gt_lines = self._resampled(pred_tiles), self._resampled(gt_tiles)
        scores = torch.cat(score_tiles)
        pred_counts = torch.tensor([len(lines) for lines in pred_tiles], device=self.device)
        gt_counts = torch.tensor([len(lines) for lines in gt_tiles], device=self.device)
        max_distance = max(self.thresholds)
        pred_index, gt_index = all_pairs(pred_counts, gt_counts)
        pred_index, gt_index, distance, aligned = match_pairs(pred_lines, gt_lines, pred_index, gt_index, max_distance,
                                                              self.buffer_radius, directed=self.directed)
        num_pred = len(scores)
        self.scores.append(scores)
        self.tp.append(greedy_match_pairs(num_pred, pred_index, gt_index, distance, scores, thresholds).float())
        self.num_gt += len(gt_lines)
        self.tile_pred_counts.append(pred_counts)
        self.tile_gt_counts.append(gt_counts)
        if self.directed:
            self.tp_directed.append(greedy_match_pairs(num_pred, pred_index[aligned], gt_index[aligned],
                                                       distance[aligned], scores, thresholds).float())
        if self.oracle:
            nearest = distance.new_full((num_pred,), float("inf")).scatter_reduce(0, pred_index, distance,
                                                                                   reduce="amin")
            # -distance for lines near a GT; the rest below every such line, still in score order
            oracle_scores = torch.where(torch.isfinite(nearest), -nearest, -1e3 - (1 - scores.clamp(0, 1)))
            self.oracle_scores.append(oracle_scores)
            self.tp_oracle.append(greedy_match_pairs(num_pred, pred_index, gt_index, distance, oracle_scores,
                                                     thresholds).float())
        if self.use_mask:
            self._update_masked(pred_lines, scores, gt_lines, pred_counts, gt_counts, targets, thresholds)

    def _update_masked(self, pred_lines: Tensor, scores: Tensor, gt_lines: Tensor, pred_counts: Tensor,
                       gt_counts: Tensor, targets: Sequence[dict[str, Tensor]], thresholds: Tensor) -> None:
        # each tile has its own raster, so only the point lookup is per tile
        pred_valid = torch.cat([points_in_mask(lines, _checked_mask(target), self.mask_resolution) for lines, target
                                in zip(pred_lines.split(pred_counts.tolist()), targets, strict=True)])
        gt_valid = torch.cat([points_in_mask(lines, _checked_mask(target), self.mask_resolution) for lines, target
                              in zip(gt_lines.split(gt_counts.tolist()), targets, strict=True)])
        kept_pred, kept_gt = pred_valid.any(1), gt_valid.any(1)
        tile_of_pred = torch.repeat_interleave(torch.arange(len(pred_counts), device=self.device), pred_counts)
        tile_of_gt = torch.repeat_interleave(torch.arange(len(gt_counts), device=self.device), gt_counts)
        counts = len(pred_counts)
        pred_index, gt_index = all_pairs(torch.bincount(tile_of_pred[kept_pred], minlength=counts),
                                         torch.bincount(tile_of_gt[kept_gt], minlength=counts))
        kept_scores = scores[kept_pred]
        pred_index, gt_index, distance, _ = match_pairs(
            pred_lines[kept_pred], gt_lines[kept_gt], pred_index, gt_index, max(self.thresholds), self.buffer_radius,
            pred_valid=pred_valid[kept_pred], gt_valid=gt_valid[kept_gt])
        self.masked_scores.append(kept_scores)
        self.masked_tp.append(greedy_match_pairs(len(kept_scores), pred_index, gt_index, distance, kept_scores,
                                                 thresholds).float())
        self.masked_num_gt += int(kept_gt.sum())

    def _summary(self, prefix: str, scores: list[Tensor] | Tensor, tp: list[Tensor] | Tensor,
                 num_gt: Tensor) -> dict[str, Tensor]:
        scores, tp = _cat_or_empty(scores, (0,)), _cat_or_empty(tp, (0, len(self.thresholds)))
        per_threshold = average_precision(scores.to(self.device), tp.to(self.device).bool(), num_gt)
        result = {prefix: per_threshold.mean()}
        result.update({f"{prefix}@{float(t)}": ap for t, ap in zip(self.thresholds, per_threshold, strict=True)})
        return result

    def tile_decisions(self, *, directed: bool = False) -> TileDecisions:
        """The plain (or, with ``directed``, the directed) TP decisions of every prediction so far, with the
        prediction and GT counts of each tile, tiles in update order (under DDP: rank order)."""
        if directed and not self.directed:
            raise ValueError("tile_decisions(directed=True) needs a metric built with directed=True")
        tp = self.tp_directed if directed else self.tp
        return TileDecisions(scores=_cat_or_empty(self.scores, (0,)),
                             true_positive=_cat_or_empty(tp, (0, len(self.thresholds))).bool(),
                             pred_counts=_cat_or_empty(self.tile_pred_counts, (0,)).long(),
                             gt_counts=_cat_or_empty(self.tile_gt_counts, (0,)).long())

    def compute(self) -> dict[str, Tensor]:
        """Dict of AP figures and counts (keys in the class docstring)."""
        result = self._summary("AP", self.scores, self.tp, self.num_gt)
        result["num_gt"] = self.num_gt.clone()
        result["num_pred"] = torch.tensor(_cat_or_empty(self.scores, (0,)).numel(), device=self.device)
        if self.directed:
            result.update(self._summary("AP_directed", self.scores, self.tp_directed, self.num_gt))
        if self.oracle:
            result.update(self._summary("AP_oracle", self.oracle_scores, self.tp_oracle, self.num_gt))
        if self.use_mask:
            result.update(self._summary("AP_masked", self.masked_scores, self.masked_tp, self.masked_num_gt))
            result["num_gt_masked"] = self.masked_num_gt.clone()
            result["num_pred_masked"] = torch.tensor(_cat_or_empty(self.masked_scores, (0,)).numel(),
                                                     device=self.device)
        return result


def _cat_or_empty(state: list[Tensor] | Tensor, empty_shape: tuple[int, ...]) -> Tensor:
    """A list state concatenated; an empty list (no update, or no tile) becomes an empty tensor."""
    if isinstance(state, list) and not state:
        return torch.zeros(empty_shape, dtype=torch.float64)
    return dim_zero_cat(state)


def _check_finite(values: Tensor, what: str, axes: str) -> None:
    """ValueError naming ``what`` and the index of its first NaN or infinite entry (axes: index names)."""
    if values.is_floating_point() and not bool(torch.isfinite(values).all()):
        first = (~torch.isfinite(values)).nonzero()[0].tolist()
        value = values[tuple(first)].item()
        raise ValueError(f"{what} holds {value} at [{', '.join(map(str, first))}] ({axes}); CenterlineAP needs "
                         f"finite coordinates and scores")


def _checked_mask(target: dict[str, Tensor]) -> Tensor:
    if "mask" not in target:
        raise ValueError('use_mask=True needs a boolean "mask" (H, W) in every target entry')
    mask = torch.as_tensor(target["mask"]).bool()
    if mask.ndim != 2:
        raise ValueError(f'targets[b]["mask"] must have shape (H, W), got {tuple(mask.shape)}')
    return mask
