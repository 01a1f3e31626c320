"""mapping.build.build_map_variants: several stitch settings of one model over the same folders share one
bucketing of each folder's trails and give the maps that separate builds give."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from trailtr_pl.format import DatasetMeta, Lane, make_trails, write_dataset
from trailtr_pl.grid import GridSpec
from trailtr_pl.mapping import build, trail_blocks

rule_based = pytest.importorskip("trailtr_pl.model.rule_based")


def _road(path: Path, name: str, lateral_m: float) -> Path:
    """Eight vehicles each way along a 120 m two-lane road at ``lateral_m``."""
    rng = np.random.default_rng(1)
    ids, t, x, y = [], [], [], []
    for k in range(16):
        xs = np.arange(0.0, 120.0, 1.0)
        forward = k % 2 == 0
        ids += [f"v{k:02d}"] * len(xs)
        t += list(np.arange(len(xs)) * 0.1)
        x += list(xs if forward else xs[::-1])
        y += list(lateral_m + (0.0 if forward else 3.5) + rng.normal(0, 0.1, len(xs)))
    lanes = [Lane("e", "lane", np.array([[0.0, lateral_m], [119.0, lateral_m]])),
             Lane("w", "lane", np.array([[119.0, lateral_m + 3.5], [0.0, lateral_m + 3.5]]))]
    return write_dataset(path, DatasetMeta(name=name), make_trails(trail_id=ids, t=t, x=x, y=y, width=1.8), lanes)


def _model(grid: GridSpec, threshold: float) -> build.MapModel:
    settings = build.settings_on_grid(grid, stride_fraction=0.5, block_m=120.0, score_threshold=threshold,
                                      batch_size=4)
    return build.MapModel(net=rule_based.RuleBasedExtractor(grid=grid), model_id="rule", settings=settings,
                          device="cpu", progress=False)


def test_variants_bucket_each_folder_once_and_match_separate_builds(tmp_path, monkeypatch) -> None:
    folders = [_road(tmp_path / "a", "a", 0.0), _road(tmp_path / "b", "b", 40.0)]
    grid = GridSpec(tile_width_m=60.0, tile_height_m=30.0, resolution_m=0.5, bins=6)
    low, high = _model(grid, 0.1), _model(grid, 1.5)  # the rule-based lines of a clean road score 1

    separate = [build.build_maps(m, build.output_plan(folders, out=tmp_path / f"separate_{i}", subfolders=True),
                                 trail_chunk_rows=500) for i, m in enumerate((low, high))]
    calls = []
    bucket = trail_blocks.bucket_segments
    monkeypatch.setattr(trail_blocks, "bucket_segments", lambda *a, **k: calls.append(a[0]) or bucket(*a, **k))
    plans = [build.output_plan(folders, out=tmp_path / f"variant_{i}", subfolders=True) for i in range(2)]
    together = build.build_map_variants([(low, plans[0]), (high, plans[1])], trail_chunk_rows=500)

    assert calls == [Path(f) / "trails.parquet" for f in folders]
    def counts(runs):  # the summaries without their timings
        return [[{k: v for k, v in summary.items() if not k.endswith("_s")} for summary in run] for run in runs]

    assert counts(together) == counts(separate)
    assert together[0][0]["lanes"] > 0 and together[1][0]["lanes"] == 0
    for i in range(2):
        for name in ("a", "b"):
            assert ((tmp_path / f"variant_{i}" / name / "lanes.geojson").read_text()
                    == (tmp_path / f"separate_{i}" / name / "lanes.geojson").read_text())


def test_variants_refuse_other_folders_or_another_bucketing(tmp_path) -> None:
    folders = [_road(tmp_path / "a", "a", 0.0), _road(tmp_path / "b", "b", 40.0)]
    grid = GridSpec(tile_width_m=60.0, tile_height_m=30.0, resolution_m=0.5, bins=6)
    model = _model(grid, 0.1)
    one = build.output_plan(folders[:1], out=tmp_path / "one", subfolders=True)
    both = build.output_plan(folders, out=tmp_path / "both", subfolders=True)
    with pytest.raises(ValueError, match="same dataset folders"):
        build.build_map_variants([(model, both), (model, one)], trail_chunk_rows=500)
    wider = replace(model, settings=replace(model.settings, tiling=replace(model.settings.tiling, block_m=240.0)))
    with pytest.raises(ValueError, match="buckets trails differently"):
        build.build_map_variants([(model, both), (wider, both)], trail_chunk_rows=500)
