"""End to end: ``predict`` with ``model=rule_based`` on a tiny synthetic trail dataset, then ``evaluate_map``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig

from trailtr_pl.config import CONF_DIR
from trailtr_pl.format import DatasetMeta, Lane, make_trails, read_lanes, write_dataset

pytest.importorskip("trailtr_pl.model.rule_based", reason="the rule-based baseline is not there yet")


def _dataset(path: Path) -> Path:
    """Ten vehicles each way along a 150 m two-lane road."""
    rng = np.random.default_rng(0)
    ids, t, x, y = [], [], [], []
    for k in range(20):
        xs = np.arange(0.0, 150.0, 1.0)
        forward = k % 2 == 0
        ids += [f"v{k:02d}"] * len(xs)
        t += list(np.arange(len(xs)) * 0.1)
        x += list(xs if forward else xs[::-1])
        y += list((0.0 if forward else 3.5) + rng.normal(0, 0.1, len(xs)))
    trails = make_trails(trail_id=ids, t=t, x=x, y=y, width=1.8)
    lanes = [Lane("e", "lane", np.array([[0.0, 0.0], [149.0, 0.0]])),
             Lane("w", "lane", np.array([[149.0, 3.5], [0.0, 3.5]]))]
    return write_dataset(path, DatasetMeta(name="road"), trails, lanes)


def _compose(config: str, overrides: list[str]):
    GlobalHydra.instance().clear()
    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose(config, overrides=overrides, return_hydra_config=True)
    HydraConfig.instance().set_config(cfg)
    return cfg


def test_predict_rule_based_writes_a_valid_map(tmp_path: Path) -> None:
    from trailtr_pl import evaluate_map, predict

    data = _dataset(tmp_path / "road")
    out = tmp_path / "map"
    cfg = _compose("predict", ["model=rule_based", "dataset=folder", f"dataset.path={data}", f"out={out}",
                               "progress=false", f"paths.log_dir={tmp_path / 'logs'}", "logger=none"])
    [summary] = predict.run(cfg)
    lanes = read_lanes(out / "lanes.geojson")
    assert summary["lanes"] == len(lanes) > 0
    assert (out / "map.png").stat().st_size > 0
    assert json.loads((out / "summary.json").read_text())["tiles"] == summary["tiles"]
    cfg = _compose("evaluate_map", [f"pred={out}", f"gt={data}", f"out={tmp_path / 'm.json'}",
                                    f"paths.log_dir={tmp_path / 'logs'}"])
    scores = evaluate_map.run(cfg)
    assert scores["precision"] > 0.5 and scores["recall"] > 0.5
    GlobalHydra.instance().clear()


def test_predict_with_the_trail_support_filter(tmp_path: Path) -> None:
    from trailtr_pl import evaluate_map, predict

    data = _dataset(tmp_path / "road")
    out = tmp_path / "map"
    cfg = _compose("predict", ["model=rule_based", "dataset=folder", f"dataset.path={data}", f"out={out}",
                               "min_support_fraction=0.7", "progress=false", f"paths.log_dir={tmp_path / 'logs'}",
                               "logger=none"])
    [summary] = predict.run(cfg)
    assert summary["lanes"] > 0
    assert json.loads((out / "tiles.json").read_text())["settings"]["stitch"]["min_support_fraction"] == 0.7
    cfg = _compose("evaluate_map", [f"pred={out}", f"gt={data}", f"out={tmp_path / 'm.json'}",
                                    f"paths.log_dir={tmp_path / 'logs'}"])
    scores = evaluate_map.run(cfg)
    assert scores["precision"] > 0.5 and scores["recall"] > 0.5
    GlobalHydra.instance().clear()


def test_recall_counts_only_driven_lanes_by_default(tmp_path: Path) -> None:
    """A GT lane that no trail drives is not held against the map's recall (but supported_only=false does)."""
    from trailtr_pl import evaluate_map
    from trailtr_pl.format import read_dataset

    data = _dataset(tmp_path / "road")
    dataset = read_dataset(data)
    undriven = Lane("n", "lane", np.array([[0.0, 40.0], [149.0, 40.0]]))
    write_dataset(data, dataset.meta, dataset.trails, [*dataset.lanes, undriven])
    prediction = tmp_path / "pred"
    write_dataset(prediction, DatasetMeta(name="pred"), dataset.trails, dataset.lanes)  # exactly the driven lanes

    scores = {}
    for supported_only in (True, False):
        cfg = _compose("evaluate_map", [f"pred={prediction}", f"gt={data}", f"supported_only={supported_only}",
                                        f"out={tmp_path / f'{supported_only}.json'}", f"paths.log_dir={tmp_path}"])
        scores[supported_only] = evaluate_map.run(cfg)
    assert scores[True]["precision"] == pytest.approx(1.0) and scores[True]["recall"] == pytest.approx(1.0)
    assert scores[False]["recall"] == pytest.approx(2 / 3, abs=0.01)  # the undriven lane is a third of the length
    assert scores[False]["precision"] == pytest.approx(1.0)


def test_two_processes_give_the_one_process_map(tmp_path: Path) -> None:
    """``devices=2``: two DDP-spawned processes (gloo on CPU), one region each, merged by rank 0."""
    from trailtr_pl import predict

    data = _dataset(tmp_path / "road")
    common = ["model=rule_based", "dataset=folder", f"dataset.path={data}", "progress=false", "block_m=60",
              f"paths.log_dir={tmp_path / 'logs'}", "logger=none"]
    [single] = predict.run(_compose("predict", [*common, f"out={tmp_path / 'one'}"]))
    [merged] = predict.run(_compose("predict", [*common, f"out={tmp_path / 'two'}", "devices=2"]))
    GlobalHydra.instance().clear()
    one, two = read_lanes(tmp_path / "one" / "lanes.geojson"), read_lanes(tmp_path / "two" / "lanes.geojson")
    assert merged["devices"] == 2 and merged["blocks"] == single["blocks"] >= 2 and len(one) > 0
    assert merged["tiles_inferred"] >= single["tiles_inferred"] == single["tiles"]  # regions infer halo tiles too
    assert json.loads((tmp_path / "two" / "summary.json").read_text())["tiles_inferred"] == merged["tiles_inferred"]
    assert [lane.id for lane in two] == [lane.id for lane in one]
    for a, b in zip(two, one, strict=True):
        assert a.successors == b.successors and np.allclose(a.points, b.points, atol=1e-6)
    assert (tmp_path / "two" / "map.png").stat().st_size > 0
    assert not list(tmp_path.glob(".two.*"))  # the per-process work folder is gone


def test_predict_update_with_another_score_threshold_restitches_without_inference(tmp_path: Path) -> None:
    from trailtr_pl import predict

    data = _dataset(tmp_path / "road")

    def run(out: str, *extra: str) -> dict:
        cfg = _compose("predict", ["model=rule_based", "dataset=folder", f"dataset.path={data}",
                                   f"out={tmp_path / out}", "progress=false", f"paths.log_dir={tmp_path / 'logs'}",
                                   "logger=none", *extra])
        [summary] = predict.run(cfg)
        return summary

    first = run("a", "score_threshold=0.1")
    # The rule-based lines of this clean road all score 1: above that threshold nothing is mapped.
    fresh = run("b", "score_threshold=1.5")
    updated = run("c", "score_threshold=1.5", f"update={tmp_path / 'a'}")
    assert first["tiles_inferred"] == first["tiles"] > 0 and updated["tiles_inferred"] == 0
    assert updated["blocks_restitched"] == updated["blocks"]
    assert (tmp_path / "c" / "lanes.geojson").read_text() == (tmp_path / "b" / "lanes.geojson").read_text()
    assert fresh["lanes"] == 0 < first["lanes"]
