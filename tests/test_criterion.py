from __future__ import annotations

import math

import pytest
import torch

from trailtr_pl.grid import PAPER_GRID, GridSpec
from trailtr_pl.model.criterion import SetCriterion

M = 6


def lines(n: int, gen: torch.Generator) -> torch.Tensor:
    """(n, M, 2) random straight-ish directed lines in [0.1, 0.9]^2."""
    start = 0.1 + 0.3 * torch.rand(n, 1, 2, generator=gen)
    step = 0.1 * (torch.rand(n, 1, 2, generator=gen) + 0.2)
    return start + step * torch.arange(M).view(1, M, 1)


def outputs_from(points: torch.Tensor, logits: torch.Tensor | None = None, aux: int = 0) -> dict:
    out = {"pred_points": points}
    if logits is not None:
        out["pred_logits"] = logits
    out["aux_outputs"] = [dict(out) for _ in range(aux)]
    return out


def test_perfect_prediction_has_zero_geometry_loss():
    gen = torch.Generator().manual_seed(0)
    gt = [lines(3, gen), lines(2, gen)]
    pred = torch.rand(2, 5, M, 2, generator=gen)
    logits = torch.full((2, 5, 1), -20.0)
    for b, g in enumerate(gt):
        pred[b, 1 : 1 + len(g)] = g
        logits[b, 1 : 1 + len(g)] = 20.0
    losses = SetCriterion(grid=PAPER_GRID)(outputs_from(pred, logits, aux=1), [{"points": g} for g in gt])
    for key in ("loss_pts", "loss_dir", "d0.loss_pts", "d0.loss_dir"):
        assert losses[key].item() == pytest.approx(0.0, abs=1e-5), key
    assert losses["loss_cls"].item() < 1e-6
    assert losses["loss"].item() == pytest.approx(sum(v.item() for k, v in losses.items() if k != "loss"))


def test_empty_targets():
    pred = torch.rand(2, 4, M, 2, requires_grad=True)
    logits = torch.zeros(2, 4, 1, requires_grad=True)
    losses = SetCriterion(grid=PAPER_GRID)(outputs_from(pred, logits, aux=1), [{"points": torch.zeros(0, M, 2)}] * 2)
    assert losses["loss_pts"].item() == 0.0 and losses["loss_dir"].item() == 0.0
    # All queries are negatives, num_gt clamps to 1: focal sum over the 8 queries at p = 0.5.
    expected = 2.0 * 8 * (1 - 0.25) * 0.5**2 * math.log(2)
    assert losses["loss_cls"].item() == pytest.approx(expected, rel=1e-5)
    losses["loss"].backward()
    assert logits.grad.abs().sum() > 0 and torch.isfinite(pred.grad).all()


def test_point_loss_is_summed_per_line_and_normalised_by_num_gt():
    gen = torch.Generator().manual_seed(1)
    gt = [lines(2, gen), lines(1, gen)]
    pred = torch.zeros(2, 3, M, 2)
    for b, g in enumerate(gt):
        pred[b, : len(g)] = g + 0.01  # every coordinate off by 0.01
    criterion = SetCriterion(grid=PAPER_GRID, weight_pts=1.0)
    losses = criterion(outputs_from(pred), [{"points": g} for g in gt])
    # Per matched line: M points x 2 coords x 0.01; three lines over num_gt = 3.
    assert losses["loss_pts"].item() == pytest.approx(M * 2 * 0.01, rel=1e-4)
    assert "loss_cls" not in losses  # no score head, no classification term


def test_direction_loss_uses_metres():
    # On a 60 x 30 m tile GT steps (du, dv) = (0.5, 1) normalised = (30, 30) m: 45° in metres.
    t = torch.linspace(0.0, 0.4, M)[:, None]
    gt = torch.cat([0.1 + t * 0.5, 0.1 + t], dim=-1)[None]
    pred = torch.cat([0.1 + t, 0.1 + t], dim=-1)[None, None]  # du : dv = 1 : 1 -> atan(30/60) in metres
    criterion = SetCriterion(weight_dir=1.0, grid=GridSpec(tile_width_m=60.0, tile_height_m=30.0))
    losses = criterion(outputs_from(pred), [{"points": gt}])
    angle = math.pi / 4 - math.atan2(30.0, 60.0)
    assert losses["loss_dir"].item() == pytest.approx((M - 1) * (1 - math.cos(angle)), rel=1e-4)


def test_one2many_repeats_the_targets():
    gen = torch.Generator().manual_seed(2)
    gt = lines(2, gen)
    k = 3
    o2m = gt.repeat(k, 1, 1)[None] + 0.01  # (1, k*2, M, 2): k copies, every coordinate off by 0.01
    outputs = outputs_from(gt[None].clone())
    outputs["one2many"] = outputs_from(torch.cat([o2m, torch.rand(1, 4, M, 2, generator=gen)], dim=1))
    criterion = SetCriterion(grid=PAPER_GRID, weight_pts=1.0, one2many_repeats=k, one2many_weight=0.5)
    losses = criterion(outputs, [{"points": gt}])
    assert losses["loss_pts"].item() == pytest.approx(0.0, abs=1e-6)
    # All k*2 copies matched, normalised by k*2 GT lines, scaled by lambda = 0.5.
    assert losses["o2m.loss_pts"].item() == pytest.approx(0.5 * M * 2 * 0.01, rel=1e-4)


def test_quality_targets_rank_close_matches_above_far_ones():
    # An exact match and one 1.5 m off: minimising the varifocal term alone drives each score to its
    # target, 1 and exp(-1.5 / 1), so scores rank the lines by fit.
    gen = torch.Generator().manual_seed(1)
    gt = lines(2, gen)
    pred = gt.clone()[None]
    pred[0, 1] += torch.tensor([0.0, 1.5 / 30.0])  # 1.5 m sideways on a 30 m high tile
    logits = torch.zeros(1, 2, 1, requires_grad=True)
    criterion = SetCriterion(quality_scale_m=1.0, grid=GridSpec(tile_width_m=60.0, tile_height_m=30.0), weight_pts=0.0, weight_dir=0.0)
    optimiser = torch.optim.SGD([logits], lr=2.0)
    for _ in range(300):
        optimiser.zero_grad()
        criterion(outputs_from(pred, logits), [{"points": gt}])["loss_cls"].backward()
        optimiser.step()
    scores = logits.detach().sigmoid().flatten()
    assert scores[0] > 0.9
    assert scores[1].item() == pytest.approx(math.exp(-1.5), abs=0.03)


def test_one2many_fill_caps_the_repeats():
    capped = SetCriterion(grid=PAPER_GRID, one2many_repeats=6, one2many_max_fill=0.5)
    assert [capped.repeats(n, 30) for n in (1, 2, 5, 10, 20)] == [6, 6, 3, 1, 1]
    assert SetCriterion(grid=PAPER_GRID, one2many_repeats=6).repeats(20, 30) == 6  # uncapped: MapTRv2's fixed k


def reference_dense_targets(lines_norm, size, grid_size, stride, directions, metres, samples_per_point=4):
    """Point by point: the cell of each segment midpoint of the densified line, and its heading class."""
    h, w = size
    H, W = grid_size
    lane = torch.zeros(len(lines_norm), h, w)
    direction = torch.zeros(len(lines_norm), directions, h, w)
    for b, tile in enumerate(lines_norm):
        for line in tile:
            dense = []
            for k in range(len(line) - 1):
                for t in range(samples_per_point):
                    dense.append(line[k] + (line[k + 1] - line[k]) * t / samples_per_point)
            dense.append(line[-1])
            for p, q in zip(dense[:-1], dense[1:], strict=True):
                step = (q - p) * metres
                heading = math.atan2(float(step[1]), float(step[0]))
                cls = min(max(math.ceil((heading + math.pi) / (2 * math.pi / directions)) - 1, 0), directions - 1)
                mid = (p + q) / 2
                col = round((float(mid[0]) * W - 0.5) / stride)
                row = round((float(mid[1]) * H - 0.5) / stride)
                if 0 <= row < h and 0 <= col < w:
                    lane[b, row, col] = 1
                    direction[b, cls, row, col] = 1
    return lane, direction


def test_dense_targets_match_the_reference():
    from trailtr_pl.model.criterion import dense_targets

    gen = torch.Generator().manual_seed(2)
    tiles = [lines(3, gen), lines(0, gen), lines(2, gen).flip(1)]
    metres = torch.tensor([60.0, 30.0])
    fast = dense_targets(tiles, (15, 30), (60, 120), 4, 8, metres)
    slow = reference_dense_targets(tiles, (15, 30), (60, 120), 4, 8, metres)
    assert torch.equal(fast[0], slow[0]) and torch.equal(fast[1], slow[1])
    assert fast[0][0].sum() > 10 and fast[0][1].sum() == 0


def test_dense_loss_is_part_of_the_total():
    gen = torch.Generator().manual_seed(3)
    gt = [lines(2, gen)]
    out = outputs_from(torch.rand(1, 4, M, 2, generator=gen), torch.zeros(1, 4, 1))
    out |= {"dense_logits": torch.zeros(1, 9, 15, 30, requires_grad=True), "grid_size": (60, 120), "dense_stride": 4}
    losses = SetCriterion(grid=PAPER_GRID, weight_dense=1.0)(out, [{"points": g} for g in gt])
    assert losses["loss_dense"].item() > 0
    losses["loss"].backward()
    assert out["dense_logits"].grad.abs().sum() > 0
