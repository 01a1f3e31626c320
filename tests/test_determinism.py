"""Two short runs with the same seed give identical metrics, whatever the loader worker count (issue 13, item 15)."""

from __future__ import annotations

import json
from pathlib import Path

from hydra_overrides import SMALL_TILE
from trailtr_pl.train import train


def _record(compose_cfg, tiny_town: Path, workers: int) -> dict:
    cfg = compose_cfg(["model=trailtr_small", "model.net.num_layers=1", "dataset=folder", f"dataset.path={tiny_town}",
                       "trainer.accelerator=cpu", "logger=none", *SMALL_TILE, f"data.num_workers={workers}",
                       "++trainer.max_steps=3", "trainer.max_epochs=2", "++trainer.limit_val_batches=2", "seed=3"])
    train(cfg)
    return json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())


def test_same_seed_same_metrics_for_0_and_2_workers(compose_cfg, tiny_town):
    runs = [_record(compose_cfg, tiny_town, workers) for workers in (0, 2, 0)]
    assert runs[0]["global_step"] == runs[1]["global_step"] == 3
    assert runs[0]["metrics"] == runs[2]["metrics"]  # the same command twice
    assert runs[0]["metrics"] == runs[1]["metrics"]  # and with loader workers
