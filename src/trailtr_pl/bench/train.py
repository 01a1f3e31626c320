"""Training throughput: ``python -m trailtr_pl.bench train [--experiment quickstart] [--steps 40]``.

Runs ``--steps`` optimiser steps of a configured model on its dataset with Lightning's SimpleProfiler
and prints samples per second (forward + backward + optimiser, data included) and the share of the
step spent waiting for the next batch. Extra arguments are Hydra overrides, e.g. ``model=trailtr``.
``--experiment none`` composes ``train`` without an experiment, so that ``profile=paper`` alone picks
the model (``experiment=quickstart`` selects its own model, which a profile does not replace).
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time


def main(argv: list[str]) -> None:
    import lightning as L
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from hydra.utils import instantiate
    from lightning.pytorch.profilers import SimpleProfiler
    from omegaconf import open_dict

    from trailtr_pl.config import CONF_DIR
    from trailtr_pl.training_setup import build_module, build_training_datamodule

    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench train")
    parser.add_argument("--experiment", default="quickstart", help="an experiment config, or none")
    parser.add_argument("--steps", type=int, default=40)
    args, overrides = parser.parse_known_args(argv)

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("train", overrides=bench_overrides(args.experiment, overrides), return_hydra_config=True)
    out = tempfile.mkdtemp(prefix="bench-train-")
    with open_dict(cfg):
        cfg.hydra.runtime.output_dir = out
    HydraConfig.instance().set_config(cfg)
    datamodule = build_training_datamodule(cfg)
    module = build_module(cfg)
    profiler = SimpleProfiler(dirpath=out, filename="profile")
    trainer: L.Trainer = instantiate(cfg.trainer, max_steps=args.steps, limit_val_batches=0, logger=False,
                                     enable_checkpointing=False, profiler=profiler, enable_progress_bar=False,
                                     num_sanity_val_steps=0)
    start = time.perf_counter()
    trainer.fit(module, datamodule=datamodule)
    wall = time.perf_counter() - start

    report = profiler.summary()
    step_total = _total(report, "run_training_batch")
    wait_total = _total(report, r"\[_TrainingEpochLoop\].train_dataloader_next")
    batch = cfg.data.batch_size
    print(f"{args.experiment} {' '.join(overrides)}: model {cfg.model.net.backbone}, d={cfg.model.net.d_model}, "
          f"{cfg.model.net.num_layers} layers; batch {batch}, grid {datamodule.in_channels} x "
          f"{datamodule.grid.shape[0]} x {datamodule.grid.shape[1]}, "
          f"{cfg.data.num_workers} workers")
    if step_total and wait_total is not None:
        print(f"  {args.steps * batch / (step_total + wait_total):.2f} samples/s over {args.steps} steps "
              f"({(step_total + wait_total) / args.steps:.3f} s/step); data wait {100 * wait_total / (step_total + wait_total):.1f}% "
              f"of the step; {wall:.0f} s wall including set-up")
    else:
        print(report)


def bench_overrides(experiment: str, overrides: list[str]) -> list[str]:
    """The Hydra overrides of ``train`` that the benchmark composes: the experiment (unless ``none``) first."""
    return ([] if experiment.lower() in ("none", "null") else [f"experiment={experiment}"]) + list(overrides)


def _total(report: str, action: str) -> float | None:
    """Total seconds of one action in SimpleProfiler's table (columns: action | mean | calls | total | %)."""
    for line in report.splitlines():
        if re.search(action, line):
            cells = [c.strip() for c in line.split("|") if c.strip()]
            return float(cells[3])
    return None
