"""Evaluate entry point: a trained checkpoint on a folder dataset, with its own grid settings."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hydra_overrides import SMALL_TILE
from trailtr_pl.evaluate import evaluate
from trailtr_pl.train import train


@pytest.fixture()
def checkpoint(compose_cfg, tiny_town) -> Path:
    cfg = compose_cfg(["model=trailtr_small", "model.net.num_layers=1", "dataset=folder", f"dataset.path={tiny_town}",
                       "trainer.accelerator=cpu", "logger=none", "bins=4", "++trainer.max_steps=2",
                       "trainer.max_epochs=1", "++trainer.limit_val_batches=1", *SMALL_TILE])
    train(cfg)
    return Path(cfg.paths.output_dir) / "checkpoints" / "last.ckpt"


def test_evaluate_checkpoint_on_a_folder_dataset(compose_cfg, tiny_town, checkpoint, capsys):
    # bins=6 here on purpose: the checkpoint's own bins=4 must win, or the network would not accept the grid.
    cfg = compose_cfg([f"ckpt={checkpoint}", "dataset=folder", f"dataset.path={tiny_town}", "bins=6",
                       "example_tiles=1", "max_tiles=6", *SMALL_TILE], config_name="evaluate")
    results = evaluate(cfg)
    out = Path(cfg.paths.output_dir)
    record = json.loads((out / "metrics.json").read_text())
    assert record["grid"]["bins"] == 4
    assert record["metrics"]["AP"] == results["AP"] and 0.0 <= results["AP"] <= 1.0
    assert {"AP_directed", "AP_masked", "AP@0.5"} <= set(results)
    assert results["num_gt"] > 0 and results["tiles"] >= 6
    assert sorted(p.name for p in (out / "tiles").glob("*.png")) == ["best_01.png", "worst_01.png"]
    assert "directed" in capsys.readouterr().out


def test_learned_model_without_checkpoint_is_a_clear_error(compose_cfg, tiny_town):
    cfg = compose_cfg(["dataset=folder", f"dataset.path={tiny_town}"], config_name="evaluate")
    with pytest.raises(ValueError, match="ckpt=PATH"):
        evaluate(cfg)


def test_rule_based_baseline_needs_no_checkpoint(compose_cfg, tiny_town):
    cfg = compose_cfg(["model=rule_based", "dataset=folder", f"dataset.path={tiny_town}", "max_tiles=4", *SMALL_TILE],
                      config_name="evaluate")
    results = evaluate(cfg)
    assert results["num_pred"] > 0 and 0.0 <= results["AP"] <= 1.0


def test_inference_options_override_the_checkpoints_and_are_recorded(compose_cfg, tiny_town, checkpoint):
    from trailtr_pl.checkpoint import CheckpointError, load_net

    net, config = load_net(checkpoint, {"ridge_search_m": 1.5, "nms_distance_m": None})
    assert net.ridge_search_m == 1.5 and net.nms_distance_m is None
    assert config["model"]["net"]["ridge_search_m"] == 1.5
    assert load_net(checkpoint)[0].ridge_search_m is None  # the checkpoint itself is untouched
    with pytest.raises(CheckpointError, match=r"inference\.num_layers: not an inference-time option"):
        load_net(checkpoint, {"num_layers": 2})

    cfg = compose_cfg([f"ckpt={checkpoint}", "dataset=folder", f"dataset.path={tiny_town}", "max_tiles=2",
                       "+inference.ridge_search_m=1.5", *SMALL_TILE], config_name="evaluate")
    evaluate(cfg)
    record = json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())
    assert record["inference"] == {"ridge_search_m": 1.5}


def test_trail_thinning_overrides_the_checkpoints_grid(compose_cfg, tiny_town, checkpoint):
    from trailtr_pl.checkpoint import load_trained
    from trailtr_pl.errors import ConfigError

    _, grid, model_id = load_trained(checkpoint, {"trail_interval_s": 0.5})
    assert grid.trail_interval_s == 0.5 and grid.bins == 4 and "trail_interval_s" in model_id
    assert load_trained(checkpoint)[1].trail_interval_s is None  # trained without thinning
    with pytest.raises(ConfigError, match=r"inference\.trail_interval_s=-1: expected a finite number > 0\.0"):
        load_trained(checkpoint, {"trail_interval_s": -1})
    cfg = compose_cfg([f"ckpt={checkpoint}", "dataset=folder", f"dataset.path={tiny_town}", "max_tiles=2",
                       "+inference.trail_interval_s=0.5", *SMALL_TILE], config_name="evaluate")
    evaluate(cfg)
    record = json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())
    assert record["grid"]["trail_interval_s"] == 0.5 and record["inference"] == {"trail_interval_s": 0.5}
