"""Recall by trail coverage (metrics.coverage) against slow references."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from trailtr_pl.metrics.coverage import coverage_recall, nearest_chamfer, share_inside_mask


def _dense(line: np.ndarray, n: int = 100) -> np.ndarray:
    """Points at n equally spaced arc lengths, by walking the segments (the reference resampling)."""
    lengths = [math.dist(line[i], line[i + 1]) for i in range(len(line) - 1)]
    total = sum(lengths)
    out = []
    for k in range(n):
        target, i = total * k / (n - 1), 0
        while i < len(lengths) - 1 and target > lengths[i]:
            target -= lengths[i]
            i += 1
        f = 0.0 if lengths[i] == 0 else min(target / lengths[i], 1.0)
        out.append(line[i] + f * (line[i + 1] - line[i]))
    return np.array(out)


def test_share_inside_mask_matches_a_point_by_point_count():
    mask = np.zeros((60, 120), dtype=bool)  # 60 m x 30 m at 0.5 m; row 0 = lowest y
    mask[20:40, :60] = True  # y in [-5, 5), x in [-30, 0)
    lines = np.array([[[-25.0, 0.0], [25.0, 0.0]],  # half inside
                      [[-20.0, 1.0], [-5.0, 1.0]],  # all inside
                      [[5.0, 0.0], [20.0, 0.0]]])  # all outside
    got = share_inside_mask(torch.tensor(lines), torch.tensor(mask), 0.5).numpy()
    for line, share in zip(lines, got, strict=True):
        points = _dense(line)
        inside = [mask[int(np.floor((y + 15) / 0.5)), int(np.floor((x + 30) / 0.5))]
                  if -30 <= x < 30 and -15 <= y < 15 else False for x, y in points]
        assert share == pytest.approx(np.mean(inside))
    assert got[0] == pytest.approx(0.5, abs=0.02) and got[1] == 1.0 and got[2] == 0.0


def test_nearest_chamfer_matches_the_definition():
    rng = np.random.default_rng(0)
    gt = rng.uniform(-20, 20, (3, 5, 2))
    pred = rng.uniform(-20, 20, (4, 7, 2))
    got = nearest_chamfer(torch.tensor(gt), torch.tensor(pred)).numpy()
    for g, value in zip(gt, got, strict=True):
        a = _dense(g)
        best = np.inf
        for p in pred:
            b = _dense(p)
            d = np.linalg.norm(a[:, None] - b[None], axis=-1)
            best = min(best, (d.min(1).mean() + d.min(0).mean()) / 2)
        assert value == pytest.approx(best, rel=1e-9)
    assert np.isinf(nearest_chamfer(torch.tensor(gt), torch.zeros(0, 7, 2, dtype=torch.float64))).all()


def test_coverage_recall_buckets_and_thresholds():
    shares = np.array([0.1, 0.6, 0.7, 0.9, 1.0, 1.0])
    nearest = np.array([2.0, 0.4, 1.0, 0.3, np.inf, 1.2])
    rows = coverage_recall(shares, nearest)
    assert [r["gt_lines"] for r in rows] == [1, 2, 1, 2]
    assert rows[1]["recall@0.5"] == 0.5 and rows[1]["recall@1.5"] == 1.0
    assert rows[3]["recall@0.5"] == 0.0 and rows[3]["recall@1.5"] == 0.5
    empty = coverage_recall(np.zeros(0), np.zeros(0))
    assert all(r["gt_lines"] == 0 and r["recall@0.5"] is None for r in empty)
