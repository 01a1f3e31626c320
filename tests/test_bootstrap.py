"""Paired bootstrap of tile AP and map F1 (``metrics.bootstrap``), against the definition: a draw is the
dataset with each drawn unit repeated as often as it was drawn, scored by the metric itself."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from test_metrics_reference import per_line_targets, random_tiles
from trailtr_pl.metrics import CenterlineAP
from trailtr_pl.metrics.bootstrap import (
    MapSamples,
    TileDecisions,
    block_keys,
    paired_ap_bootstrap,
    paired_map_f1_bootstrap,
    resampled_ap,
    unit_weights,
    weighted_average_precision,
)
from trailtr_pl.metrics.functional import average_precision


def _tiles(seed: int, num_tiles: int):
    """random_tiles with distinct scores: replicated tiles then rank exactly as weighted ones (no ties)."""
    preds, targets = random_tiles(seed, num_tiles)
    rng = np.random.default_rng(seed + 100)
    scores = rng.permutation(sum(len(p["scores"]) for p in preds)) / 1000 + 0.001
    start = 0
    for pred in preds:
        pred["scores"] = torch.tensor(scores[start:start + len(pred["scores"])])
        start += len(pred["scores"])
    return preds, per_line_targets(targets)


def _metric(preds, targets) -> CenterlineAP:
    metric = CenterlineAP(directed=True)
    metric.update(preds, targets)
    return metric


def test_unit_weights_draw_with_replacement_and_repeat_with_the_seed():
    weights = unit_weights(7, 500, seed=3)
    assert weights.shape == (500, 7) and np.all(weights.sum(1) == 7) and np.all(weights == np.round(weights))
    assert np.array_equal(weights, unit_weights(7, 500, seed=3))
    assert not np.array_equal(weights, unit_weights(7, 500, seed=4))
    assert abs(weights.mean() - 1.0) < 1e-12 and 0.5 < weights.var() < 1.2  # binomial(7, 1/7): variance 6/7
    with pytest.raises(ValueError, match="at least one unit"):
        unit_weights(0, 10, seed=0)


def test_weighted_ap_equals_ap_of_the_replicated_predictions():
    rng = np.random.default_rng(0)
    scores = torch.tensor(rng.permutation(40) / 40.0)
    hits = torch.tensor(rng.random((40, 3)) < 0.4)
    counts = rng.integers(0, 4, size=(6, 40))
    num_gt = torch.tensor([25.0, 30.0, 0.0, 12.0, 40.0, 18.0])
    weighted = weighted_average_precision(scores, hits, torch.tensor(counts, dtype=torch.float64), num_gt)
    for d in range(len(counts)):
        index = torch.tensor(np.repeat(np.arange(40), counts[d]))
        expected = (average_precision(scores[index], hits[index], num_gt[d]) if num_gt[d] > 0
                    else torch.zeros(3, dtype=torch.float64))
        assert torch.allclose(weighted[d], expected, atol=1e-12), d
    ones = weighted_average_precision(scores, hits, torch.ones(1, 40, dtype=torch.float64), num_gt[:1])
    assert torch.allclose(ones[0], average_precision(scores, hits, 25))


@pytest.mark.parametrize("seed", [0, 1])
def test_a_redrawn_dataset_scores_as_the_metric_on_the_repeated_tiles(seed):
    preds, targets = _tiles(seed, 9)
    metric = _metric(preds, targets)
    decisions = metric.tile_decisions()
    assert decisions.num_tiles == 9 and int(decisions.pred_counts.sum()) == len(decisions.scores)
    assert decisions.gt_counts.tolist() == [len(t["lines"]) for t in targets]
    assert resampled_ap(decisions, np.ones((1, 9)))[0] == pytest.approx(float(metric.compute()["AP"]), abs=1e-12)
    weights = unit_weights(9, 4, seed=seed)
    drawn = resampled_ap(decisions, weights)
    for d in range(4):
        picks = np.repeat(np.arange(9), weights[d].astype(int))
        replicated = _metric([preds[k] for k in picks], [targets[k] for k in picks])
        assert drawn[d] == pytest.approx(float(replicated.compute()["AP"]), abs=1e-12), d
    directed = metric.tile_decisions(directed=True)
    assert resampled_ap(directed, np.ones((1, 9)))[0] == pytest.approx(float(metric.compute()["AP_directed"]))


def test_tile_decisions_follow_the_update_order_over_several_updates():
    preds, targets = _tiles(2, 8)
    metric = CenterlineAP()
    metric.update(preds[:3], targets[:3])
    metric.update(preds[3:], targets[3:])
    whole = _metric(preds, targets).tile_decisions()
    split = metric.tile_decisions()
    for name in ("scores", "true_positive", "pred_counts", "gt_counts"):
        assert torch.equal(getattr(split, name), getattr(whole, name)), name
    empty = CenterlineAP().tile_decisions()
    assert empty.num_tiles == 0 and empty.true_positive.shape == (0, 3)
    with pytest.raises(ValueError, match="directed=True"):
        CenterlineAP(directed=False).tile_decisions(directed=True)


def test_paired_ap_bootstrap():
    preds, targets = _tiles(3, 12)
    a = _metric(preds, targets).tile_decisions()
    same = paired_ap_bootstrap(a, a, draws=300, seed=0)
    assert (same.difference, same.low, same.high, same.share_ahead, same.units) == (0.0, 0.0, 0.0, 0.5, 12)
    # b: the same lines with every TP turned into an FP in two tiles; a is never behind it on any draw.
    tile = torch.repeat_interleave(torch.arange(12), a.pred_counts)
    worse = a.true_positive & ~torch.isin(tile, torch.tensor([1, 4]))[:, None]
    b = TileDecisions(a.scores, worse, a.pred_counts, a.gt_counts)
    interval = paired_ap_bootstrap(a, b, draws=400, seed=1, level=0.9, margin=0.0)
    whole = np.ones((1, 12))
    assert interval.difference == pytest.approx(resampled_ap(a, whole)[0] - resampled_ap(b, whole)[0])
    assert interval.difference > 0 and 0 <= interval.low <= interval.difference <= interval.high
    assert interval.share_ahead > 0.5 and interval.share_above_margin <= interval.share_ahead
    weights = unit_weights(12, 400, seed=1)
    differences = resampled_ap(a, weights) - resampled_ap(b, weights)
    assert (interval.low, interval.high) == pytest.approx(tuple(np.quantile(differences, [0.05, 0.95])))
    assert interval.to_dict()["draws"] == 400
    other = TileDecisions(a.scores, a.true_positive, a.pred_counts, a.gt_counts + 1)
    with pytest.raises(ValueError, match="same tiles"):
        paired_ap_bootstrap(a, other, draws=10, seed=0)
    with pytest.raises(ValueError, match="level"):
        paired_ap_bootstrap(a, a, draws=10, seed=0, level=1.0)


def _samples(rng: np.random.Generator, pred_hit: float, gt_hit: float, offset: float = 0.0) -> MapSamples:
    pred_xy = rng.uniform(0, 160, (300, 2)) + offset
    gt_xy = rng.uniform(0, 160, (260, 2)) + offset
    return MapSamples(pred_xy=pred_xy, pred_weight=rng.uniform(0.2, 0.5, 300), pred_matched=rng.random(300) < pred_hit,
                      gt_xy=gt_xy, gt_weight=rng.uniform(0.2, 0.5, 260), gt_matched=rng.random(260) < gt_hit)


def _pooled_f1(maps, weight_of) -> float:
    """F1 of the maps of all recordings as one map, each sample counted weight_of(recording, xy) times."""
    total = {"pred": [0.0, 0.0], "gt": [0.0, 0.0]}
    for r, samples in enumerate(maps):
        for side, xy, weight, matched in (("pred", samples.pred_xy, samples.pred_weight, samples.pred_matched),
                                          ("gt", samples.gt_xy, samples.gt_weight, samples.gt_matched)):
            for point, w, hit in zip(xy, weight, matched, strict=True):
                count = weight_of(r, point)
                total[side][0] += count * w
                total[side][1] += count * w * hit
    precision, recall = total["pred"][1] / total["pred"][0], total["gt"][1] / total["gt"][0]
    return 2 * precision * recall / (precision + recall)


def test_paired_map_f1_bootstrap_redraws_blocks_of_every_recording():
    rng = np.random.default_rng(5)
    a = [_samples(rng, 0.8, 0.7), _samples(rng, 0.7, 0.6, offset=-40.0)]
    b = [_samples(rng, 0.6, 0.7), _samples(rng, 0.7, 0.5, offset=-40.0)]
    interval = paired_map_f1_bootstrap(a, b, block_m=50.0, draws=5, seed=2, level=0.5)
    assert interval.difference == pytest.approx(_pooled_f1(a, lambda r, p: 1) - _pooled_f1(b, lambda r, p: 1))
    # Units: (recording, block) over both models' predicted and GT samples, in sorted key order.
    keys = sorted({(r, *map(int, block_keys(p[None], 50.0)[0])) for maps in (a, b) for r, s in enumerate(maps)
                   for p in np.concatenate([s.pred_xy, s.gt_xy])})
    assert interval.units == len(keys)
    weights = unit_weights(len(keys), 5, seed=2)
    unit = {key: u for u, key in enumerate(keys)}
    differences = []
    for d in range(5):
        def count(r, point, d=d):
            return weights[d, unit[(r, *map(int, block_keys(point[None], 50.0)[0]))]]
        differences.append(_pooled_f1(a, count) - _pooled_f1(b, count))
    assert (interval.low, interval.high) == pytest.approx(tuple(np.quantile(differences, [0.25, 0.75])))
    assert interval.share_ahead == pytest.approx(np.mean(np.array(differences) > 0))
    assert block_keys(np.array([[-0.1, 49.9], [50.0, 100.0]]), 50.0).tolist() == [[-1, 0], [1, 2]]
    with pytest.raises(ValueError, match="same recordings"):
        paired_map_f1_bootstrap(a, b[:1], block_m=50.0, draws=5, seed=0)
    with pytest.raises(ValueError, match="block_m"):
        paired_map_f1_bootstrap(a, b, block_m=0.0, draws=5, seed=0)
