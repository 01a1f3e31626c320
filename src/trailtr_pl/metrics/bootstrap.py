"""Paired bootstrap of a difference between two models scored on the same data (tile AP, map F1).

The real samples are small (AV2: 35 tiles, 68 GT lines, 1.5 km of lanes), so a difference of a few AP
or of 0.005 map F1 between a checkpoint and the baseline may be noise. The bootstrap redraws the data,
not the models: each draw picks units with replacement (tiles for AP; square blocks of the map, from
every recording, for map F1), scores **both** models on the same draw, and keeps the difference. The
spread of those differences is the interval; the share of draws in which the first model is ahead says
how often it would stay ahead on a sample like this one.

Tile AP is not a mean over tiles (predictions are ranked over the whole dataset), so a draw is scored
from each tile's fixed TP/FP decisions: a tile drawn ``k`` times counts its predictions and GT lines
``k`` times (:func:`weighted_average_precision`, equal to AP over the tiles concatenated ``k`` times when
scores are distinct). The decisions themselves are per tile (MapTR's greedy matching never looks across
tiles), so they need not be recomputed. Map precision and recall are length shares, so a draw sums each
block's matched and total lengths ``k`` times.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor


@dataclass(frozen=True)
class TileDecisions:
    """The AP metric's decisions over a dataset, with the tile each one belongs to.

    ``scores``: (N,) every prediction, tiles in evaluation order; ``true_positive``: (N, T) bool per
    threshold; ``pred_counts``: (K,) predictions per tile (sum N); ``gt_counts``: (K,) GT lines per tile.
    """

    scores: Tensor
    true_positive: Tensor
    pred_counts: Tensor
    gt_counts: Tensor

    @property
    def num_tiles(self) -> int:
        return len(self.gt_counts)


@dataclass(frozen=True)
class PairedInterval:
    """Bootstrap of ``a - b``: the difference on the data as it is, the percentile interval of the draws'
    differences at ``level``, the share of draws with ``a`` ahead (ties count half), and the share of draws
    with ``a`` ahead by more than ``margin`` (a target's lead; None without one)."""

    difference: float
    low: float
    high: float
    share_ahead: float
    level: float
    draws: int
    units: int
    margin: float | None = None
    share_above_margin: float | None = None

    def to_dict(self) -> dict[str, float | None]:
        return {"difference": self.difference, "low": self.low, "high": self.high, "share_ahead": self.share_ahead,
                "level": self.level, "draws": self.draws, "units": self.units, "margin": self.margin,
                "share_above_margin": self.share_above_margin}


def unit_weights(num_units: int, draws: int, seed: int) -> np.ndarray:
    """(draws, num_units) float64: how often each unit is drawn in each of ``draws`` resamples of
    ``num_units`` units with replacement (each row sums to ``num_units``); deterministic in ``seed``."""
    if num_units < 1 or draws < 1:
        raise ValueError(f"the bootstrap needs at least one unit and one draw, got {num_units} units and {draws} draws")
    picks = np.random.default_rng(seed).integers(0, num_units, size=(draws, num_units))
    weights = np.zeros((draws, num_units))
    np.add.at(weights, (np.arange(draws)[:, None], picks), 1.0)
    return weights


def weighted_average_precision(scores: Tensor, true_positive: Tensor, weights: Tensor, num_gt: Tensor) -> Tensor:
    """VOC "area" AP (``functional.average_precision``) with each prediction counted ``weights`` times,
    for many weightings at once.

    Args:
        scores: (N,) all predictions.
        true_positive: (N, T) bool.
        weights: (D, N) non-negative counts of each prediction in each of D resamples.
        num_gt: (D,) GT lines of each resample.

    Returns:
        (D, T) float64 AP; 0 for a resample without GT. Ties in score keep input order, as in
        ``average_precision``; a prediction of weight 0 is left out.
    """
    order = torch.sort(scores, descending=True, stable=True).indices
    hit = true_positive[order].double()  # (N, T)
    w = weights[:, order].double().unsqueeze(-1)  # (D, N, 1)
    tp = (w * hit).cumsum(1)
    fp = (w * (1 - hit)).cumsum(1)
    eps = torch.finfo(torch.float32).eps
    recall = tp / num_gt.double().clamp_min(eps)[:, None, None]
    precision = tp / (tp + fp).clamp_min(eps)
    zeros = recall.new_zeros(len(w), 1, hit.shape[1])
    recall = torch.cat([zeros, recall, zeros + 1], 1)
    precision = torch.cat([zeros, precision, zeros], 1)
    envelope = precision.flip(1).cummax(1).values.flip(1)
    ap = ((recall[:, 1:] - recall[:, :-1]) * envelope[:, 1:]).sum(1)
    return torch.where(num_gt[:, None] > 0, ap, torch.zeros_like(ap))


def resampled_ap(decisions: TileDecisions, tile_weights: np.ndarray) -> np.ndarray:
    """(D,) mean AP over thresholds of each resample (``tile_weights``: (D, K) counts of each tile)."""
    weights = torch.as_tensor(tile_weights, dtype=torch.float64)
    tile_of_pred = torch.repeat_interleave(torch.arange(decisions.num_tiles), decisions.pred_counts.long().cpu())
    num_gt = weights @ decisions.gt_counts.double().cpu()
    ap = weighted_average_precision(decisions.scores.cpu(), decisions.true_positive.cpu().bool(),
                                    weights[:, tile_of_pred], num_gt)
    return ap.mean(1).numpy()


def paired_interval(a: np.ndarray, b: np.ndarray, observed: float, *, level: float, units: int,
                    margin: float | None = None) -> PairedInterval:
    """Percentile interval, share ahead and share above ``margin`` of the per-draw differences ``a - b``
    ((D,) each) of a bootstrap over ``units`` units; ``observed`` is the difference on the data as it is."""
    if not 0 < level < 1:
        raise ValueError(f"the interval's level must lie strictly between 0 and 1, got {level!r}")
    difference = np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)
    tail = (1 - level) / 2
    low, high = np.quantile(difference, [tail, 1 - tail])
    ahead = float(np.mean(difference > 0) + 0.5 * np.mean(difference == 0))
    above = None if margin is None else float(np.mean(difference > margin))
    return PairedInterval(difference=float(observed), low=float(low), high=float(high), share_ahead=ahead,
                          level=float(level), draws=len(difference), units=units,
                          margin=None if margin is None else float(margin), share_above_margin=above)


def paired_ap_bootstrap(a: TileDecisions, b: TileDecisions, *, draws: int, seed: int, level: float = 0.95,
                        margin: float | None = None) -> PairedInterval:
    """Mean AP (0-1) of ``a`` minus that of ``b`` on the same tiles, tiles redrawn ``draws`` times;
    ``margin`` in the same units (0.1: ten points)."""
    if a.num_tiles != b.num_tiles or not torch.equal(a.gt_counts.cpu(), b.gt_counts.cpu()):
        raise ValueError(f"a paired bootstrap needs both models on the same tiles: {a.num_tiles} and {b.num_tiles} "
                         f"tiles, GT lines {int(a.gt_counts.sum())} and {int(b.gt_counts.sum())}")
    weights = unit_weights(a.num_tiles, draws, seed)
    ones = np.ones((1, a.num_tiles))
    observed = float(resampled_ap(a, ones)[0] - resampled_ap(b, ones)[0])
    return paired_interval(resampled_ap(a, weights), resampled_ap(b, weights), observed, level=level,
                           units=a.num_tiles, margin=margin)


@dataclass(frozen=True)
class MapSamples:
    """One map's length samples against the GT of one recording, as the map metric matched them.

    ``pred_xy``: (P, 2) predicted-lane samples, ``pred_weight``: (P,) metres each stands for,
    ``pred_matched``: (P,) bool (a GT lane within tolerance and direction: precision); ``gt_xy``,
    ``gt_weight``, ``gt_matched``: the same for the GT lanes recall counts (matched by a predicted lane).
    """

    pred_xy: np.ndarray
    pred_weight: np.ndarray
    pred_matched: np.ndarray
    gt_xy: np.ndarray
    gt_weight: np.ndarray
    gt_matched: np.ndarray


def block_keys(xy: np.ndarray, block_m: float) -> np.ndarray:
    """(P, 2) int64: the square block of side ``block_m`` (a grid anchored at the origin) of each point."""
    return np.floor(np.asarray(xy, dtype=np.float64).reshape(-1, 2) / block_m).astype(np.int64)


def _block_sums(maps: Sequence[Sequence[MapSamples]], block_m: float) -> np.ndarray:
    """(M, U, 4) per model m and block u: predicted length, its matched part, GT length, its matched part.

    ``maps[m][r]`` is model m's map of recording r; blocks are keyed by recording and position, and the
    blocks of every model and of the GT form one set of units, so that each draw is the same for all."""
    keys, parts = [], []
    for m, recordings in enumerate(maps):
        for r, samples in enumerate(recordings):
            for xy, weight, matched, column in ((samples.pred_xy, samples.pred_weight, samples.pred_matched, 0),
                                                (samples.gt_xy, samples.gt_weight, samples.gt_matched, 2)):
                block = block_keys(xy, block_m)
                keys.append(np.column_stack([np.full(len(block), r), block]))
                parts.append((m, column, np.asarray(weight, dtype=np.float64), np.asarray(matched, dtype=bool)))
    if not keys or not sum(len(k) for k in keys):
        raise ValueError("the map bootstrap needs at least one length sample")
    _, unit = np.unique(np.concatenate(keys), axis=0, return_inverse=True)
    unit = unit.reshape(-1)
    sums = np.zeros((len(maps), int(unit.max()) + 1, 4))
    start = 0
    for key, (m, column, weight, matched) in zip(keys, parts, strict=True):
        ids = unit[start:start + len(key)]
        start += len(key)
        np.add.at(sums[m, :, column], ids, weight)
        np.add.at(sums[m, :, column + 1], ids, weight * matched)
    return sums


def _f1_of_sums(totals: np.ndarray) -> np.ndarray:
    """(..., 4) summed lengths -> (...) F1, as ``map_metric``: a share of no length is 0."""
    precision = np.divide(totals[..., 1], totals[..., 0], out=np.zeros(totals.shape[:-1]), where=totals[..., 0] > 0)
    recall = np.divide(totals[..., 3], totals[..., 2], out=np.zeros(totals.shape[:-1]), where=totals[..., 2] > 0)
    both = precision + recall
    return np.divide(2 * precision * recall, both, out=np.zeros_like(both), where=both > 0)


def paired_map_f1_bootstrap(a: Sequence[MapSamples], b: Sequence[MapSamples], *, block_m: float, draws: int,
                            seed: int, level: float = 0.95) -> PairedInterval:
    """Pooled map F1 of model ``a`` minus model ``b`` (one ``MapSamples`` per recording, the same recordings
    in the same order), with the square blocks of every recording redrawn ``draws`` times."""
    if len(a) != len(b):
        raise ValueError(f"a paired bootstrap needs both models' maps of the same recordings, got {len(a)} and {len(b)}")
    if not block_m > 0:
        raise ValueError(f"block_m must be positive metres, got {block_m!r}")
    sums = _block_sums([a, b], block_m)  # (2, U, 4)
    weights = unit_weights(sums.shape[1], draws, seed)
    f1 = _f1_of_sums(np.einsum("du,muk->mdk", weights, sums))  # (2, D)
    observed = _f1_of_sums(sums.sum(1))
    return paired_interval(f1[0], f1[1], float(observed[0] - observed[1]), level=level, units=sums.shape[1])
