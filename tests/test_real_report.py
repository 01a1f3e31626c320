"""``real_report``: a checkpoint and the rule-based baseline, tile AP and map F1 per dataset and recording,
with the figures of ``evaluate``, ``predict`` and ``evaluate_map`` run on their own (issue 15, item 4)."""

from __future__ import annotations

import json
import math
import re
import shutil
from pathlib import Path

import pytest

from conftest import SHARED
from hydra_overrides import SMALL_TILE
from test_evaluate import checkpoint  # noqa: F401  (the tiny trained checkpoint fixture)
from test_mapping_predict import _dataset
from test_predict_outputs import _road
from trailtr_pl.errors import ConfigError
from trailtr_pl.real_report import (
    CEILING_REACH,
    CEILING_RIDGE,
    bootstrap_lines,
    coverage_table,
    pool_map_scores,
    real_report,
    recording_table,
    summary_table,
    unmapped_lines,
)

QUIET = ["progress=false", "logger=none"]


def _direct_map_scores(compose_cfg, folder: Path, out: Path, model: list[str]) -> dict[str, float]:
    """``predict`` then ``evaluate_map`` of one recording, as a user would run them."""
    from trailtr_pl import evaluate_map, predict

    predict.run(compose_cfg([*model, "dataset=folder", f"dataset.path={folder}", f"out={out}", "split=val",
                             *QUIET, *SMALL_TILE], config_name="predict"))
    return evaluate_map.run(compose_cfg([f"pred={out}", f"gt={folder}", f"out={out.parent / (out.name + '.json')}"],
                                        config_name="evaluate_map"))


def test_rows_match_evaluate_and_evaluate_map(compose_cfg, checkpoint, tmp_path, capfd):  # noqa: F811
    """Two small datasets (two roads; the second of them alone), the tiny checkpoint with an inference override and
    the baseline: every row is what evaluate, or predict + evaluate_map, give on their own."""
    from trailtr_pl.evaluate import evaluate

    roads = tmp_path / "roads"
    _road(roads / "a", name="short", offset=200.0)
    single = _dataset(roads / "b")  # named "road"
    inference = "+inference.ridge_search_m=1.5"
    cfg = compose_cfg([f"ckpt={checkpoint}", f"datasets=[{roads},{single}]", inference, *QUIET, *SMALL_TILE],
                      config_name="real_report")
    record = real_report(cfg)
    assert "batch/s" not in capfd.readouterr().err  # progress=false: no tile-scoring progress bars either
    out = Path(cfg.paths.output_dir)
    assert json.loads((out / "real_report.json").read_text())["rows"] == record["rows"]
    markdown = (out / "real_report.md").read_text()
    assert record["inference"] == {"ridge_search_m": 1.5}

    # One row per dataset x model, then the two ceilings; the same per recording.
    models = ("checkpoint", "rule-based", CEILING_REACH, CEILING_RIDGE)
    assert [(r["dataset"], r["model"]) for r in record["rows"]] == [
        (dataset, model) for dataset in ("roads", "b") for model in models]
    assert [(r["dataset"], r["recording"], r["model"]) for r in record["recordings"]] == [
        *(("roads", name, model) for model in models for name in ("short", "road")),
        *(("b", "road", model) for model in models)]
    assert summary_table(record["rows"]) in markdown and recording_table(record["recordings"]) in markdown
    assert coverage_table(record["rows"]) in markdown and "Recall by trail coverage" in markdown
    rows = {(r["dataset"], r["model"]): r for r in record["rows"]}
    for row in record["rows"]:  # every GT line of a model's rows lands in one coverage bucket
        if row["model"] in (CEILING_REACH, CEILING_RIDGE):
            assert "coverage" not in row and row["map_f1"] is None
            continue
        assert len(row["coverage"]) == 4 and sum(b["gt_lines"] for b in row["coverage"]) == row["num_gt"]
        assert all(b["recall@1.5"] is None or b["recall@0.5"] <= b["recall@1.5"] for b in row["coverage"])

    # Tile AP: evaluate itself, with the same inference override; the baseline on the checkpoint's grid
    # (bins=4 and the small tiles it was trained with), which evaluate model=rule_based bins=4 also builds.
    learned = evaluate(compose_cfg([f"ckpt={checkpoint}", "dataset=folder", f"dataset.path={roads}", inference,
                                    *SMALL_TILE], config_name="evaluate"))
    rule = evaluate(compose_cfg(["model=rule_based", "bins=4", "dataset=folder", f"dataset.path={roads}",
                                 *SMALL_TILE], config_name="evaluate"))
    assert rule["AP"] > 0
    for label, direct in (("checkpoint", learned), ("rule-based", rule)):
        row = rows[("roads", label)]
        for key in ("AP", "AP@0.5", "AP@1.0", "AP@1.5", "AP_directed", "AP_masked"):
            assert row[key] == pytest.approx(direct[key]), (label, key)
        assert (row["tiles"], row["num_gt"], row["recordings"]) == (direct["tiles"], direct["num_gt"], 2)
        # The per-recording tiles add up to the dataset's.
        per = [r for r in record["recordings"] if r["dataset"] == "roads" and r["model"] == label]
        assert sum(r["tiles"] for r in per) == row["tiles"] and sum(r["num_gt"] for r in per) == row["num_gt"]

    # Map scores: predict + evaluate_map of the one-recording dataset, for each model.
    for label, model in (("checkpoint", [f"ckpt={checkpoint}", inference]),
                         ("rule-based", ["model=rule_based", "bins=4"])):
        direct = _direct_map_scores(compose_cfg, single, tmp_path / "direct" / label, model)
        row = rows[("b", label)]
        for key in ("precision", "recall", "f1", "topo_f1", "pred_km", "gt_km", "pred_km_unmapped", "precision_mapped"):
            if math.isnan(direct[key]):
                assert row[f"map_{key}"] is None, (label, key)
            else:
                assert row[f"map_{key}"] == pytest.approx(direct[key]), (label, key)
        [same] = [r for r in record["recordings"] if r["dataset"] == "roads" and r["recording"] == "road"
                  and r["model"] == label]
        assert same["map_f1"] == pytest.approx(row["map_f1"])  # the same recording in the two-road dataset
    assert rows[("b", "rule-based")]["map_f1"] > 0.3
    assert unmapped_lines(record["rows"], 5.0)[0].startswith("- roads: map beyond the GT map (over 5 m")
    assert "\n".join(unmapped_lines(record["rows"], 5.0)) in markdown

    # The paired bootstrap, per dataset: on the data as it is, its differences are the rows'.
    boot = record["bootstrap"]
    assert [r["dataset"] for r in boot["rows"]] == ["roads", "b"] and boot["draws"] == 2000
    for row in boot["rows"]:
        learned_row, rule_row = rows[(row["dataset"], "checkpoint")], rows[(row["dataset"], "rule-based")]
        assert row["ap"]["difference"] == pytest.approx(learned_row["AP"] - rule_row["AP"], abs=1e-9)
        assert row["ap"]["units"] == learned_row["tiles"] and row["ap"]["low"] <= row["ap"]["high"]
        assert row["map_f1"]["difference"] == pytest.approx(learned_row["map_f1"] - rule_row["map_f1"], abs=1e-9)
        assert row["map_f1"]["units"] >= 1 and row["ap"]["margin"] == pytest.approx(0.1)
    assert boot["rows"][0]["map_recordings"] == ["short", "road"]
    assert "\n".join(bootstrap_lines(boot)) in markdown and "paired redraws" in markdown

    # The ceilings: scored on the same tiles and GT lines; the trails cover these simulated roads end to end,
    # so cutting the GT lines to them costs little, and the report reads the models against the on-ridge one.
    for dataset in ("roads", "b"):
        reach, ridge = rows[(dataset, CEILING_REACH)], rows[(dataset, CEILING_RIDGE)]
        assert (reach["tiles"], reach["num_gt"]) == (ridge["tiles"], ridge["num_gt"]) == \
            (rows[(dataset, "checkpoint")]["tiles"], rows[(dataset, "checkpoint")]["num_gt"])
        assert reach["AP"] > 0.8 and ridge["AP"] > 0.5
    assert f"on-ridge ceiling ({100 * rows[('roads', CEILING_RIDGE)]['AP']:.1f})" in markdown
    assert record["ceiling"]["ridge"]["search_m"] == 1.5  # the checkpoint's snapping, with the override
    assert (out / "maps" / "roads" / "checkpoint" / "short" / "lanes.geojson").is_file()


def test_a_reference_checkpoint_is_scored_and_compared_on_the_same_tiles(compose_cfg, checkpoint, tmp_path):  # noqa: F811
    """The same checkpoint as its own reference: identical rows, and a paired bootstrap of exactly zero."""
    single = _dataset(tmp_path / "b")
    cfg = compose_cfg([f"ckpt={checkpoint}", f"reference_ckpt={checkpoint}", f"datasets=[{single}]", "ceilings=false",
                       "bootstrap.draws=200", *QUIET, *SMALL_TILE], config_name="real_report")
    record = real_report(cfg)
    rows = {r["model"]: r for r in record["rows"]}
    assert list(rows) == ["checkpoint", "reference checkpoint", "rule-based"]
    for key in ("AP", "AP@0.5", "num_gt", "map_f1", "map_precision", "map_pred_km"):
        assert rows["reference checkpoint"][key] == rows["checkpoint"][key], key
    against = {r["against"]: r for r in record["bootstrap"]["rows"]}
    assert list(against) == ["rule-based", "reference checkpoint"]
    same = against["reference checkpoint"]
    for part in ("ap", "map_f1"):
        assert (same[part]["difference"], same[part]["low"], same[part]["high"], same[part]["share_ahead"]) == \
            (0.0, 0.0, 0.0, 0.5), part
    assert same["ap"]["margin"] is None and against["rule-based"]["ap"]["margin"] == pytest.approx(0.1)
    markdown = (Path(cfg.paths.output_dir) / "real_report.md").read_text()
    assert "- b: checkpoint minus reference checkpoint: AP +0.0 points, map F1 +0.000" in markdown
    assert "- b: checkpoint minus reference checkpoint, 200 paired redraws" in markdown
    assert record["reference_ckpt"] == str(checkpoint) and "reference checkpoint" in markdown.split("Tile AP in %")[1]

    cfg = compose_cfg([f"reference_ckpt={checkpoint}", f"datasets=[{single}]", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match="reference_ckpt=.*compared with ckpt, which is missing"):
        real_report(cfg)


def test_pooled_map_scores_are_those_of_one_map():
    a = {"precision": 0.5, "recall": 1.0, "topo_precision": 1.0, "topo_recall": float("nan"), "pred_km": 2.0,
         "gt_km": 1.0, "pred_lanes": 3.0, "gt_lanes": 2.0, "pred_links": 1.0, "gt_links": 0.0,
         "pred_km_unmapped": 1.0, "precision_mapped": 1.0}
    b = {"precision": 1.0, "recall": 0.5, "topo_precision": 0.0, "topo_recall": 0.5, "pred_km": 1.0,
         "gt_km": 3.0, "pred_lanes": 1.0, "gt_lanes": 4.0, "pred_links": 1.0, "gt_links": 2.0,
         "pred_km_unmapped": 0.0, "precision_mapped": 1.0}
    pooled = pool_map_scores([a, b])
    assert pooled["precision"] == pytest.approx(2 / 3)  # (1 + 1) matched of 3 predicted km
    assert pooled["recall"] == pytest.approx(2.5 / 4)   # (1 + 1.5) matched of 4 GT km
    assert pooled["f1"] == pytest.approx(2 * (2 / 3) * 0.625 / (2 / 3 + 0.625))
    assert pooled["topo_precision"] == pytest.approx(0.5) and pooled["topo_recall"] == pytest.approx(0.5)
    assert (pooled["pred_km"], pooled["gt_lanes"], pooled["gt_links"]) == (3.0, 6.0, 2.0)
    # a's unmatched km lies beyond the GT map: without it, 2 matched of 2 km.
    assert pooled["pred_km_unmapped"] == 1.0 and pooled["precision_mapped"] == pytest.approx(1.0)


def test_a_missing_dataset_is_a_clear_error_before_any_work(compose_cfg, tiny_town, tmp_path):
    missing = tmp_path / "no_such_recordings"
    cfg = compose_cfg([f"datasets=[{tiny_town},{missing}]", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match=rf"datasets\[1\]: .*neither a dataset preset .*{re.escape(str(missing))} "
                                          rf"does not exist"):
        real_report(cfg)
    assert not (Path(cfg.paths.output_dir) / "maps").exists()

    from trailtr_pl.sources.errors import RawDataNotFoundError

    cfg = compose_cfg(["datasets=[commonroad]", f"paths.data_root={tmp_path / 'raw'}", *QUIET],
                      config_name="real_report")
    with pytest.raises(RawDataNotFoundError, match=re.escape(str(tmp_path / "raw" / "commonroad"))):
        real_report(cfg)

    cfg = compose_cfg(["datasets=[sim_organic]", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match="preset 'sim_organic' .* cannot be resolved here: .*sensor_source"):
        real_report(cfg)
    cfg = compose_cfg(["baseline_enabled=false", f"datasets=[{tiny_town}]", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match="nothing to evaluate"):
        real_report(cfg)
    cfg = compose_cfg([f"datasets=[{tiny_town}]", "bootstrap.level=1.0", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match=r"bootstrap.level=1.0: .*below 1"):
        real_report(cfg)
    cfg = compose_cfg([f"datasets=[{tiny_town}]", "metric.unmapped_m=0.5", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match=r"metric.unmapped_m=0.5: below metric.tol_m=1.0"):
        real_report(cfg)


@pytest.mark.skipif(not (SHARED / "data" / "real").is_dir(), reason="no shared real samples (../shared/data/real)")
def test_shared_real_samples_with_the_baseline(compose_cfg, tmp_path):
    """The default presets on one recording of each shared sample (kept short), rule-based only: no
    trained checkpoint is at hand in the tests."""
    real = SHARED / "data" / "real"
    root = tmp_path / "raw"
    (root / "av2").mkdir(parents=True)
    (root / "commonroad").mkdir()
    log = min((p for p in (real / "av2").iterdir() if p.is_dir()),
              key=lambda p: sum(f.stat().st_size for f in p.rglob("*") if f.is_file()))
    shutil.copytree(log, root / "av2" / log.name)  # a copy: the converters do not follow folder links
    shutil.copy(real / "commonroad" / "USA_Lanker-1_1_T-1.xml", root / "commonroad")
    cfg = compose_cfg([f"paths.data_root={root}", "data.resolution_m=0.5", "data.num_workers=0",
                       "data.persistent_workers=false", "data.pin_memory=false", *QUIET], config_name="real_report")
    record = real_report(cfg)
    assert [(r["dataset"], r["model"], r["recordings"]) for r in record["rows"]] == [
        (dataset, model, 1) for dataset in ("av2", "commonroad") for model in ("rule-based", CEILING_REACH, CEILING_RIDGE)]
    for row in record["rows"]:
        assert row["num_gt"] > 0 and 0.0 <= row["AP"] <= 1.0
        assert (row["map_f1"] is not None) == (row["model"] == "rule-based")
    markdown = (Path(cfg.paths.output_dir) / "real_report.md").read_text()
    assert "| commonroad | rule-based |" in markdown and "No checkpoint" in markdown


def test_the_command_names_a_missing_folder_in_one_error_line(tmp_path):
    import subprocess
    import sys

    missing = tmp_path / "converted" / "my_city"
    result = subprocess.run([sys.executable, "-m", "trailtr_pl.real_report", f"datasets=[av2,{missing}]",
                             f"hydra.run.dir={tmp_path / 'run'}", f"paths.cache_dir={tmp_path / 'cache'}"],
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr[-2000:]
    assert "Traceback" not in result.stderr
    [line] = [text for text in result.stderr.splitlines() if text.startswith("error:")]
    assert "datasets[1]" in line and str(missing) in line


def test_other_score_thresholds_restitch_the_stored_predictions(compose_cfg, checkpoint, tmp_path):  # noqa: F811
    """Each extra threshold re-stitches every map without inferring a tile; its column at the default
    threshold is the summary table's map score, and a threshold above every score maps nothing."""
    single = _dataset(tmp_path / "b")
    cfg = compose_cfg([f"ckpt={checkpoint}", f"datasets=[{single}]", "ceilings=false", "bootstrap.draws=0",
                       "map.other_score_thresholds=[0.5,2.0,0.1]", *QUIET, *SMALL_TILE], config_name="real_report")
    record = real_report(cfg)
    by_key = {(r["model"], r["score_threshold"]): r for r in record["thresholds"]}
    assert sorted(by_key) == [(model, t) for model in ("checkpoint", "rule-based") for t in (0.1, 0.5, 2.0)]
    for row in record["rows"]:
        assert by_key[(row["model"], 0.1)]["map_f1"] == row["map_f1"]
        assert by_key[(row["model"], 2.0)]["map_pred_km"] == 0.0 and by_key[(row["model"], 2.0)]["map_f1"] == 0.0
    maps = Path(cfg.paths.output_dir) / "maps" / "b"
    for model in ("checkpoint", "rule-based"):
        summary = json.loads((maps / f"{model}_threshold_0.5" / "road" / "summary.json").read_text())
        assert summary["tiles_inferred"] == 0 and summary["blocks_restitched"] == summary["blocks"] > 0
    markdown = (Path(cfg.paths.output_dir) / "real_report.md").read_text()
    assert "| dataset | model | threshold 0.1 | threshold 0.5 | threshold 2 |" in markdown

    cfg = compose_cfg([f"datasets=[{single}]", "map.other_score_thresholds=[-1]", *QUIET], config_name="real_report")
    with pytest.raises(ConfigError, match=r"map.other_score_thresholds=\[-1\]: expected a list of numbers >= 0"):
        real_report(cfg)
