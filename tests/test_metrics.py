"""CenterlineAP on hand-made cases: protocol corner cases, variants, validation."""

from __future__ import annotations

import pytest
import torch

from trailtr_pl.metrics import CenterlineAP
from trailtr_pl.metrics.functional import average_precision, resample_polylines


def straight_lanes(offsets: list[float], length: float = 20.0, num_vertices: int = 10) -> torch.Tensor:
    """(len(offsets), num_vertices, 2) lanes along +x at the given y offsets."""
    x = torch.linspace(-length / 2, length / 2, num_vertices, dtype=torch.float64)
    return torch.stack([torch.stack([x, torch.full_like(x, y)], -1) for y in offsets])


def evaluate(pred_lines, scores, gt_lines, **kwargs) -> dict[str, torch.Tensor]:
    metric = CenterlineAP(**kwargs)
    metric.update([{"lines": pred_lines, "scores": torch.as_tensor(scores, dtype=torch.float64)}],
                  [{"lines": gt_lines}])
    return metric.compute()


def test_perfect_predictions_give_ap_one():
    gt = straight_lanes([-6.0, -2.0, 2.0, 6.0])
    result = evaluate(gt.clone(), [0.9, 0.8, 0.7, 0.6], gt)
    for key in ("AP", "AP@0.5", "AP@1.0", "AP@1.5", "AP_directed"):
        assert result[key].item() == pytest.approx(1.0), key
    assert result["num_gt"].item() == 4 and result["num_pred"].item() == 4


def test_sideways_shift_of_0_7_m_fails_only_the_tightest_threshold():
    gt = straight_lanes([-6.0, 0.0, 6.0])
    shifted = gt + torch.tensor([0.0, 0.7], dtype=torch.float64)
    result = evaluate(shifted, [0.5, 0.5, 0.5], gt)
    assert result["AP@0.5"].item() == 0.0
    assert result["AP@1.0"].item() == pytest.approx(1.0)
    assert result["AP@1.5"].item() == pytest.approx(1.0)
    assert result["AP"].item() == pytest.approx(2 / 3)


def test_distance_equal_to_threshold_is_a_match():
    # MapTR compares similarity -d >= -threshold
    gt = straight_lanes([0.0])
    result = evaluate(gt + torch.tensor([0.0, 0.5], dtype=torch.float64), [1.0], gt, thresholds=(0.5,))
    assert result["AP"].item() == pytest.approx(1.0)


def test_no_predictions_give_zero():
    result = evaluate(torch.zeros(0, 2, 2), [], straight_lanes([0.0, 4.0]))
    assert result["AP"].item() == 0.0 and result["num_pred"].item() == 0


def test_no_ground_truth_anywhere_gives_zero():
    result = evaluate(straight_lanes([0.0]), [0.9], torch.zeros(0, 5, 2))
    assert result["AP"].item() == 0.0 and result["AP_directed"].item() == 0.0 and result["num_gt"].item() == 0
    with pytest.warns(UserWarning, match="before the ``update``"):
        assert CenterlineAP().compute()["AP"].item() == 0.0  # nothing updated at all


def test_duplicate_of_a_matched_gt_is_a_false_positive():
    gt = straight_lanes([0.0, 5.0])
    preds = torch.stack([gt[0], gt[0], gt[1]])
    metric = CenterlineAP(directed=False)
    metric.update([{"lines": preds, "scores": torch.tensor([0.9, 0.8, 0.7])}], [{"lines": gt}])
    result = metric.compute()
    assert metric.tp[0][:, 0].tolist() == [1.0, 0.0, 1.0]
    # recall 1/2 at precision 1, then recall 1 at precision 2/3
    assert result["AP@0.5"].item() == pytest.approx(0.5 * 1 + 0.5 * 2 / 3)


def test_prediction_whose_nearest_gt_is_taken_is_a_false_positive_even_if_another_qualifies():
    gt = straight_lanes([0.0, 0.8])
    preds = torch.stack([gt[0], gt[0] + torch.tensor([0.0, 0.3], dtype=torch.float64)])
    metric = CenterlineAP(thresholds=(1.0,), directed=False)
    metric.update([{"lines": preds, "scores": torch.tensor([0.9, 0.8])}], [{"lines": gt}])
    metric.compute()
    assert metric.tp[0][:, 0].tolist() == [1.0, 0.0]


def test_constant_scores_break_ties_by_input_order():
    gt = straight_lanes([0.0])
    preds = torch.stack([gt[0] + torch.tensor([0.0, 0.4], dtype=torch.float64), gt[0]])
    metric = CenterlineAP(directed=False)
    metric.update([{"lines": preds, "scores": torch.ones(2)}], [{"lines": gt}])
    metric.compute()
    assert metric.tp[0][:, 0].tolist() == [1.0, 0.0]


def test_reversed_prediction_is_tp_in_plain_and_fp_in_directed_ap():
    gt = straight_lanes([0.0, 5.0])
    preds = torch.stack([gt[0], gt[1].flip(0)])
    result = evaluate(preds, [0.9, 0.8], gt)
    assert result["AP"].item() == pytest.approx(1.0)
    assert result["AP_directed"].item() == pytest.approx(0.5)  # only the first GT is found, at precision 1


def test_predictions_with_different_vertex_counts_than_gt_are_resampled():
    gt = straight_lanes([0.0], num_vertices=2)
    result = evaluate(straight_lanes([0.0], num_vertices=37), [1.0], gt)
    assert result["AP"].item() == pytest.approx(1.0)


def test_masked_ap_ignores_points_and_lines_outside_the_trail_area():
    resolution, height, width = 0.5, 40, 80  # tile x in [-20, 20), y in [-10, 10)
    mask = torch.zeros(height, width, dtype=torch.bool)
    mask[:, : width // 2] = True  # trail area: x < 0
    lane = straight_lanes([0.0])[0]
    outside_lane = straight_lanes([-5.0], length=8.0)[0] + torch.tensor([10.0, 0.0], dtype=torch.float64)
    gt = torch.stack([lane, outside_lane])
    # follows the lane where there are trails, then wanders off 3 m to the side
    wandering = torch.tensor([[-10.0, 0.0], [0.0, 0.0], [0.5, 3.0], [10.0, 3.0]], dtype=torch.float64)
    outside_pred = torch.tensor([[5.0, 8.0], [9.0, 8.0], [12.0, 8.0], [15.0, 8.0]], dtype=torch.float64)
    metric = CenterlineAP(use_mask=True, mask_resolution=resolution)
    metric.update([{"lines": torch.stack([wandering, outside_pred]), "scores": torch.tensor([0.9, 0.8])}],
                  [{"lines": gt, "mask": mask}])
    result = metric.compute()
    assert result["AP@0.5"].item() == 0.0
    assert result["AP_masked"].item() == pytest.approx(1.0)
    assert result["num_gt_masked"].item() == 1 and result["num_pred_masked"].item() == 1


def test_resampling_spaces_points_evenly_along_the_polyline():
    corner = torch.tensor([[[0.0, 0.0], [3.0, 0.0], [3.0, 1.0], [3.0, 1.0]]], dtype=torch.float64)
    points = resample_polylines(corner, 9)
    spacing = (points[0, 1:] - points[0, :-1]).norm(dim=-1)
    assert torch.allclose(points[0, [0, -1]], corner[0, [0, -1]])
    assert torch.allclose(spacing[points[0, 1:, 1] == 0], torch.tensor(0.5, dtype=torch.float64))


def test_average_precision_without_predictions_is_zero_per_threshold():
    ap = average_precision(torch.zeros(0), torch.zeros(0, 3, dtype=torch.bool), 5)
    assert ap.tolist() == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("kwargs, message", [
    ({"thresholds": ()}, "thresholds"),
    ({"thresholds": (0.5, -1.0)}, "thresholds"),
    ({"thresholds": (0.5, 0.5)}, "distinct"),
    ({"num_sample_points": 1}, "num_sample_points"),
    ({"num_sample_points": 10.5}, "num_sample_points"),
    ({"mask_resolution": 0.0}, "mask_resolution"),
    ({"use_mask": True}, "mask_resolution"),  # no default cell size: the grid's resolution is required
    ({"buffer_radius": -2.0}, "buffer_radius"),
])
def test_constructor_rejects_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        CenterlineAP(**kwargs)


def test_update_rejects_bad_inputs():
    gt = straight_lanes([0.0])
    metric = CenterlineAP(use_mask=True, mask_resolution=0.3)
    with pytest.raises(ValueError, match="one entry per tile"):
        metric.update([], [{"lines": gt}])
    with pytest.raises(ValueError, match="mask"):
        metric.update([{"lines": gt, "scores": torch.ones(1)}], [{"lines": gt}])
    with pytest.raises(ValueError, match="P >= 2"):
        metric.update([{"lines": gt[:, :1], "scores": torch.ones(1)}], [{"lines": gt}])
    with pytest.raises(ValueError, match="scores"):
        metric.update([{"lines": gt, "scores": torch.ones(2)}], [{"lines": gt}])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_matches_cpu():
    gt = straight_lanes([-4.0, 0.0, 4.0])
    preds = torch.cat([gt + torch.tensor([0.0, 0.7], dtype=torch.float64), gt.flip(1)])
    scores = torch.linspace(1, 0, 6)
    results = []
    for device in ("cpu", "cuda"):
        metric = CenterlineAP().to(device)
        metric.update([{"lines": preds.to(device), "scores": scores.to(device)}], [{"lines": gt.to(device)}])
        results.append({k: v.item() for k, v in metric.compute().items()})
    assert results[0] == pytest.approx(results[1])


def test_oracle_ranking_puts_true_positives_first():
    # Two exact lines scored below two far-off guesses: AP suffers from the ranking, AP_oracle does not.
    gt = straight_lanes([-3.0, 3.0])
    far = straight_lanes([20.0, 25.0])
    preds = torch.cat([far, gt])
    result = evaluate(preds, [0.9, 0.8, 0.2, 0.1], gt, oracle=True)
    assert result["AP"].item() == pytest.approx(0.5)  # precision envelope 1/2 over the whole recall range
    assert result["AP_oracle"].item() == pytest.approx(1.0)
    # With the right order already, the oracle changes nothing.
    same = evaluate(torch.cat([gt, far]), [0.9, 0.8, 0.2, 0.1], gt, oracle=True)
    assert same["AP_oracle"].item() == pytest.approx(same["AP"].item())


def test_oracle_ranking_prefers_the_closer_of_two_candidates():
    # Both lines are near the one GT: by score the 1.2 m-off line takes it (a TP only at 1.5 m), the oracle
    # lets the exact one take it (a TP at every threshold).
    gt = straight_lanes([0.0])
    preds = torch.cat([gt + torch.tensor([0.0, 1.2], dtype=torch.float64), gt])
    result = evaluate(preds, [0.9, 0.1], gt, oracle=True)
    assert result["AP_oracle@0.5"].item() == pytest.approx(1.0)
    assert result["AP@1.5"].item() == pytest.approx(1.0) and result["AP@0.5"].item() == pytest.approx(0.5)


@pytest.mark.parametrize("value", [float("nan"), float("inf"), float("-inf")])
@pytest.mark.parametrize("field", ["pred lines", "scores", "gt lines"])
def test_update_rejects_nan_and_inf_naming_input_tile_and_field(value, field):
    """NaN scored as a miss (or, as a score, ranked first) silently before; now a ValueError that says where."""
    line = torch.tensor([[[0.0, 0.0], [10.0, 0.0]]])
    good = ({"lines": line, "scores": torch.ones(1)}, {"lines": line})
    pred, target = {"lines": line.clone(), "scores": torch.ones(1)}, {"lines": line.clone()}
    if field == "pred lines":
        pred["lines"][0, 1, 1] = value
        expected = r'preds\[1\]\["lines"\] holds .* at \[0, 1, 1\]'
    elif field == "scores":
        pred["scores"][0] = value
        expected = r'preds\[1\]\["scores"\] holds .* at \[0\]'
    else:
        target["lines"][0, 0, 0] = value
        expected = r'targets\[1\]\["lines"\] holds .* at \[0, 0, 0\]'
    with pytest.raises(ValueError, match=expected):
        CenterlineAP().update([good[0], pred], [good[1], target])


def test_far_from_origin_coordinates_keep_matches_near_the_threshold():
    """UTM-sized frames (5e5 m): the coarse pruning must not drop true matches 0.5 mm inside the threshold."""
    generator = torch.Generator().manual_seed(0)
    along = torch.linspace(0, 0.02, 2, dtype=torch.float64)[:, None] * torch.tensor([1.0, -1.0],
                                                                                       dtype=torch.float64) / 2 ** 0.5
    shift = torch.tensor([1.4995, 1.4995], dtype=torch.float64) / 2 ** 0.5  # 1.4995 m across the line
    gts = [(along + torch.rand(2, generator=generator, dtype=torch.float64) * 30)[None] for _ in range(100)]
    results = {}
    for origin in (0.0, 5e5, 5e6):
        metric = CenterlineAP(thresholds=(1.5,), directed=False)
        metric.update([{"lines": gt + shift + origin, "scores": torch.ones(1)} for gt in gts],
                      [{"lines": gt + origin} for gt in gts])
        results[origin] = float(metric.compute()["AP"])
    assert results == {0.0: 1.0, 5e5: 1.0, 5e6: 1.0}
