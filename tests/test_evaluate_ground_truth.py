"""evaluate refuses an AP over zero GT lines instead of reporting 0.0 (issue 13, item 10)."""

from __future__ import annotations

from pathlib import Path

import pytest

from hydra_overrides import SMALL_TILE
from trailtr_pl.errors import DatasetConfigError
from trailtr_pl.evaluate import evaluate
from trailtr_pl.evaluation import check_ground_truth, format_results
from trailtr_pl.format import read_dataset, write_dataset


def _copy(tiny_town: Path, out: Path, *, lanes: bool, shift_m: float = 0.0) -> Path:
    town = read_dataset(Path(tiny_town) / "town0", derive=False)
    trails = town.trails.copy()
    trails["x"] += shift_m
    return write_dataset(out, town.meta, trails, town.lanes if lanes else None)


@pytest.mark.parametrize("case", ["no_lanes", "trails_far_from_lanes"])
def test_zero_ground_truth_is_refused(compose_cfg, tiny_town, tmp_path, case):
    data = _copy(tiny_town, tmp_path / "data", lanes=case != "no_lanes", shift_m=5000.0 if case != "no_lanes" else 0)
    cfg = compose_cfg(["model=rule_based", "dataset=folder", f"dataset.path={data}", *SMALL_TILE],
                      config_name="evaluate")
    with pytest.raises(DatasetConfigError, match="no ground-truth lane in any of its"):
        evaluate(cfg)
    assert not (Path(cfg.paths.output_dir) / "metrics.json").exists()


def test_few_tiles_with_ground_truth_warn(capsys):
    results = {"num_gt": 3, "num_pred": 5, "tiles": 10, "tiles_with_gt": 2}
    check_ground_truth(results, where="x/val")
    assert "only 2 of 10 tiles have a ground-truth lane" in capsys.readouterr().err
    results.update({f"AP{s}": 0.5 for s in ("", "@0.5", "@1.0", "@1.5")})
    assert "GT lines 3 in 2 of 10 tiles" in format_results(results, title="t")


def test_evaluate_map_refuses_ground_truth_without_lanes(compose_cfg, tiny_town, tmp_path):
    from trailtr_pl import evaluate_map

    gt = _copy(tiny_town, tmp_path / "gt", lanes=True)
    (gt / "lanes.geojson").write_text('{"type": "FeatureCollection", "features": []}')
    cfg = compose_cfg([f"pred={gt}", f"gt={gt}", f"out={tmp_path / 'm.json'}"], config_name="evaluate_map")
    with pytest.raises(DatasetConfigError, match="holds no lane"):
        evaluate_map.run(cfg)
