"""End to end as a user runs it: train the quickstart recipe briefly, then map a town it never saw with
the checkpoint (``predict``), and check the map folder: a valid lanes.geojson, a PNG and a summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from trailtr_pl.format import read_lanes


def _train_quickstart(compose_cfg, tiny_town: Path) -> Path:
    from trailtr_pl.train import train

    cfg = compose_cfg(["experiment=quickstart", "dataset=folder", f"dataset.path={tiny_town}", "trainer.max_epochs=1",
                       "trainer.check_val_every_n_epoch=1", "+trainer.limit_val_batches=1", "data.tiles_per_epoch=4",
                       "data.batch_size=2", "data.num_workers=0", "data.persistent_workers=false", "logger=none"])
    train(cfg)
    [ckpt] = Path(cfg.paths.output_dir).rglob("last.ckpt")
    return ckpt


def _predict(compose_cfg, ckpt: Path, dataset: list[str], out: Path) -> dict:
    from trailtr_pl import predict

    [summary] = predict.run(compose_cfg([f"ckpt={ckpt}", *dataset, f"out={out}", "progress=false", "logger=none"],
                                        config_name="predict"))
    lanes = read_lanes(out / "lanes.geojson")  # read_lanes validates against the trail format's lanes schema
    assert summary["lanes"] == len(lanes)
    assert (out / "map.png").stat().st_size > 10_000
    assert json.loads((out / "summary.json").read_text()) == summary
    return summary


def test_quickstart_checkpoint_maps_an_unseen_town(compose_cfg, tiny_town, tmp_path):
    ckpt = _train_quickstart(compose_cfg, tiny_town)
    summary = _predict(compose_cfg, ckpt, ["dataset=folder", f"dataset.path={tiny_town / 'town1'}"], tmp_path / "map")
    assert summary["tiles"] > 0 and summary["tiles_inferred"] == summary["tiles"]


@pytest.mark.slow
def test_quickstart_checkpoint_maps_the_held_out_simulated_town(compose_cfg, tiny_town, tmp_path):
    """The held-out town of ``sim_organic`` (its test split, simulated with SUMO here)."""
    ckpt = _train_quickstart(compose_cfg, tiny_town)
    summary = _predict(compose_cfg, ckpt, ["dataset=sim_organic", "split=test"], tmp_path / "map")
    assert summary["tiles"] > 500 and summary["area_km2"] > 0.1
