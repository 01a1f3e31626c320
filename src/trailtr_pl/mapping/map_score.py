"""A whole map scored against a trail dataset's lanes: the files read, the supported-lanes recall.

``score_map`` reads a predicted map (a lanes.geojson or a map folder) and the lanes of a trail dataset
and returns ``map_metric.map_metrics`` over them; with ``supported_only`` recall counts only the lanes
the dataset's own trails drive. ``python -m trailtr_pl.evaluate_map`` and ``real_report`` both run it.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from trailtr_pl.data.support import filter_supported_lanes
from trailtr_pl.errors import DatasetConfigError
from trailtr_pl.format import LANES_FILE, TRAILS_FILE, read_dataset, read_lanes
from trailtr_pl.mapping.map_metric import MapMetricSettings, SampleMatch, f1_score, map_metrics_and_matches
from trailtr_pl.metrics.bootstrap import MapSamples


def _lanes_path(path: str | Path) -> Path:
    path = Path(path)
    return path / LANES_FILE if path.is_dir() else path


def supported_subset(gt: str | Path, lanes: list, *, min_support_fraction: float) -> list:
    """The GT lanes that the GT dataset's own trails drive (the yaw-matched filter of tile ground truth)."""
    folder = Path(gt) if Path(gt).is_dir() else Path(gt).parent
    if not (folder / TRAILS_FILE).exists():
        raise FileNotFoundError(f"supported_only=true needs the trails of the GT dataset: {folder / TRAILS_FILE} "
                                f"is missing (or pass supported_only=false)")
    return filter_supported_lanes(lanes, read_dataset(folder).trails, min_support_fraction=min_support_fraction)


def score_map(pred: str | Path, gt: str | Path, *, settings: MapMetricSettings,
              supported_only: bool = True, min_support_fraction: float = 0.5) -> dict[str, float]:
    """Geometric and topological precision/recall/F1 of the map ``pred`` (a lanes.geojson or a map folder)
    against the lanes of the trail dataset ``gt`` (a folder or its lanes.geojson).

    Precision is always measured against every GT lane (a predicted lane on a real lane is right even
    where few trails drove it). With ``supported_only``, recall counts only the lanes the dataset's trails
    support, since no map built from trails can know the others."""
    return score_map_and_samples(pred, gt, settings=settings, supported_only=supported_only,
                                 min_support_fraction=min_support_fraction)[0]


def score_map_and_samples(pred: str | Path, gt: str | Path, *, settings: MapMetricSettings,
                          supported_only: bool = True, min_support_fraction: float = 0.5
                          ) -> tuple[dict[str, float], MapSamples]:
    """``score_map`` and the length samples behind its precision and recall, for a bootstrap: the predicted
    samples as matched against every GT lane, the GT samples recall counts (with ``supported_only``, those
    of the driven lanes) as matched against the predicted lanes."""
    pred_lanes, gt_lanes = read_lanes(_lanes_path(pred)), read_lanes(_lanes_path(gt))
    if not gt_lanes:
        raise DatasetConfigError(f"gt={gt}: holds no lane; precision and recall against no ground truth mean "
                                 f"nothing")
    scores, pred_match, gt_match = map_metrics_and_matches(pred_lanes, gt_lanes, settings=settings)
    if supported_only:
        driven = supported_subset(gt, gt_lanes, min_support_fraction=min_support_fraction)
        if not driven:
            raise DatasetConfigError(f"gt={gt}: none of its {len(gt_lanes)} lanes is driven by its trails, so "
                                     f"recall over driven lanes is undefined (are the trails on their lanes? "
                                     f"supported_only=false measures against every lane)")
        against_driven, _, gt_match = map_metrics_and_matches(pred_lanes, driven, settings=settings)
        for key in ("recall", "topo_recall", "gt_km", "gt_lanes", "gt_links"):
            scores[key] = against_driven[key]
        scores["f1"] = f1_score(scores["precision"], scores["recall"])
        scores["topo_f1"] = f1_score(scores["topo_precision"], scores["topo_recall"])
    return scores, _samples(pred_match, gt_match)


def _samples(pred_match: SampleMatch, gt_match: SampleMatch) -> MapSamples:
    return MapSamples(pred_xy=pred_match.xy, pred_weight=pred_match.weight, pred_matched=pred_match.matched_lane >= 0,
                      gt_xy=gt_match.xy, gt_weight=gt_match.weight, gt_matched=gt_match.matched_lane >= 0)


def metric_settings(cfg: Any) -> MapMetricSettings:
    """The matching tolerances of an ``evaluate_map`` config (or any config with its keys)."""
    return MapMetricSettings(tol_m=float(cfg.tol_m), max_angle_deg=float(cfg.max_angle_deg),
                             end_window_m=float(cfg.end_window_m), slack_m=float(cfg.slack_m),
                             unmapped_m=float(cfg.unmapped_m))
