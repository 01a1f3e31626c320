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


def test_a_seeded_run_starts_from_the_same_weights_whatever_drew_from_the_rng_before(compose_cfg):
    # `bench learning` evaluates the baseline in-process before it trains; that evaluation draws from the
    # global RNG, and its curve once came from a model initialised differently from `train`'s (44.1 AP
    # at step 1,600 against `train`'s 43.3 with the same seed).
    import torch

    from trailtr_pl.training_setup import build_seeded_run

    cfg = compose_cfg(["experiment=quickstart", "seed=5"])
    _, first = build_seeded_run(cfg)
    torch.rand(1000), torch.randn(7)  # what an evaluation's data loader and sampler would draw
    _, second = build_seeded_run(cfg)
    state = second.state_dict()
    assert all(torch.equal(value, state[key]) for key, value in first.state_dict().items())
