"""Whole-map metric on simple cases: identical, shifted, reversed, partial maps."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trailtr_pl.format import Lane
from trailtr_pl.geometry import sample_polylines
from trailtr_pl.mapping.map_metric import MapMetricSettings, map_metrics, match_samples


def _map(shift: tuple[float, float] = (0.0, 0.0), reverse: bool = False) -> list[Lane]:
    """A 100 m lane that splits into a straight and a turning connector, plus one unconnected lane."""
    offset = np.asarray(shift)
    turn = np.linspace(0.0, np.pi / 2, 20)
    geometry = {
        "a": np.array([[0.0, 0.0], [100.0, 0.0]]),
        "b": np.array([[100.0, 0.0], [140.0, 0.0]]),
        "c": np.stack([100 + 20 * np.sin(turn), 20 - 20 * np.cos(turn)], axis=1),
        "d": np.array([[0.0, 50.0], [80.0, 50.0]]),
    }
    links = {"a": ("b", "c")}
    lanes = []
    for name, points in geometry.items():
        points = points + offset
        lanes.append(Lane(name, "lane", points[::-1] if reverse else points, () if reverse else links.get(name, ())))
    return lanes


def test_identical_maps_score_one() -> None:
    scores = map_metrics(_map(), _map())
    for key in ("precision", "recall", "f1", "topo_precision", "topo_recall", "topo_f1"):
        assert scores[key] == pytest.approx(1.0), key
    assert scores["pred_links"] == scores["gt_links"] == 2


def test_map_shifted_by_two_metres_scores_zero() -> None:
    # Without the curve: a curve shifted by 2 m overlaps itself where it runs along the shift.
    def straight(lanes: list[Lane]) -> list[Lane]:
        return [Lane(lane.id, lane.kind, lane.points, tuple(s for s in lane.successors if s != "c"))
                for lane in lanes if lane.id != "c"]

    scores = map_metrics(straight(_map(shift=(0.0, 2.0))), straight(_map()))
    assert scores["precision"] == 0.0 and scores["recall"] == 0.0
    assert scores["topo_precision"] == 0.0 and scores["topo_recall"] == 0.0


def test_reversed_direction_scores_zero() -> None:
    scores = map_metrics(_map(reverse=True), _map())
    assert scores["precision"] == 0.0 and scores["recall"] == 0.0 and scores["f1"] == 0.0
    assert math.isnan(scores["topo_precision"]) and scores["topo_recall"] == 0.0


def test_half_a_map_has_full_precision_and_partial_recall() -> None:
    gt = _map()
    pred = [lane for lane in gt if lane.id == "d"]
    scores = map_metrics(pred, gt)
    total = 100 + 40 + 80 + 10 * math.pi
    assert scores["precision"] == pytest.approx(1.0)
    assert scores["recall"] == pytest.approx(80 / total, abs=0.01)


def test_a_lane_cut_in_two_keeps_topology() -> None:
    gt = _map()
    cut = [Lane("a1", "lane", np.array([[0.0, 0.0], [50.0, 0.0]]), ("a2",)),
           Lane("a2", "lane", np.array([[50.0, 0.0], [100.0, 0.0]]), ("b", "c"))] + gt[1:]
    scores = map_metrics(cut, gt)
    assert scores["topo_precision"] == pytest.approx(1.0) and scores["topo_recall"] == pytest.approx(1.0)


def _distance_to_polyline(point: np.ndarray, polyline: np.ndarray) -> float:
    """Exact distance from a point to a polyline, one segment at a time (the reference)."""
    best = math.inf
    for a, b in zip(polyline[:-1], polyline[1:], strict=True):
        ab = b - a
        t = 0.0 if not ab.any() else min(1.0, max(0.0, float((point - a) @ ab) / float(ab @ ab)))
        best = min(best, float(np.linalg.norm(point - (a + t * ab))))
    return best


def test_length_beyond_the_gt_map_is_reported_apart() -> None:
    gt = _map()
    far = Lane("far", "lane", np.array([[0.0, 200.0], [30.0, 200.0]]), ())
    beside = Lane("beside", "lane", np.array([[0.0, 53.0], [20.0, 53.0]]), ())  # 3 m off lane d: off, not beyond
    scores = map_metrics([*gt, far, beside], gt)
    total = 100 + 40 + 80 + 10 * math.pi
    assert scores["pred_km_unmapped"] == pytest.approx(0.030)
    assert scores["precision"] == pytest.approx(total / (total + 50), abs=1e-3)
    assert scores["precision_mapped"] == pytest.approx(total / (total + 20), abs=1e-3)
    assert map_metrics(gt, gt)["pred_km_unmapped"] == 0.0 and map_metrics(gt, gt)["precision_mapped"] == 1.0


def test_samples_beyond_the_map_agree_with_exact_distances() -> None:
    rng = np.random.default_rng(3)
    reference = [Lane(f"r{i}", "lane", np.cumsum(rng.normal(0, 8, (5, 2)), axis=0), ()) for i in range(4)]
    lanes = [Lane(f"p{i}", "lane", rng.uniform(-30, 30, (2, 2)) + rng.uniform(-20, 20, 2), ()) for i in range(30)]
    settings = MapMetricSettings(unmapped_m=4.0)
    beyond = match_samples(lanes, reference, settings=settings).unmapped
    samples = sample_polylines([lane.points for lane in lanes], settings.step_m)
    exact = np.array([min(_distance_to_polyline(p, lane.points) for lane in reference) for p in samples.xy])
    assert beyond.shape == exact.shape and beyond.any() and (~beyond).any()
    # The fast one measures to GT samples 0.1 m apart, so it may differ within a few millimetres of the limit.
    clear = np.abs(exact - settings.unmapped_m) > 0.01
    assert np.array_equal(beyond[clear], exact[clear] > settings.unmapped_m)


def test_the_unmapped_distance_may_not_undercut_the_match_tolerance() -> None:
    with pytest.raises(ValueError, match="unmapped_m=0.5 is below tol_m=1.0"):
        MapMetricSettings(unmapped_m=0.5)
