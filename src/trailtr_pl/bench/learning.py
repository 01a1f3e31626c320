"""Learning curve: ``python -m trailtr_pl.bench learning [--experiment quickstart] [--every 400] [overrides]``.

Trains the experiment exactly as ``python -m trailtr_pl.train`` would (same config, schedule and seed),
but validates every ``--every`` optimiser steps, and prints one row per validation: steps, wall and CPU
seconds so far (this process and its loader workers), AP, AP@0.5/1.0/1.5, directed AP and oracle-ranked
AP (see ``CenterlineAP(oracle=True)``). The last row is the run's own final validation. The configured
rule-based baseline (``conf/model/rule_based.yaml``) is scored on the same validation tiles first, so the
table says at which step and CPU time the learned model passes it. Extra arguments are Hydra overrides.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import lightning as L

from trailtr_pl.bench.cpu_time import cpu_seconds

_COLUMNS = ("AP", "AP@0.5", "AP@1.0", "AP@1.5", "AP_directed", "AP_oracle")


class LearningCurve(L.Callback):
    """Records the validation metrics, wall and CPU seconds at every validation (sanity checks excluded)."""

    def __init__(self) -> None:
        self.rows: list[dict[str, float]] = []
        self.start_wall = time.perf_counter()
        self.start_cpu = cpu_seconds()

    def on_validation_end(self, trainer: L.Trainer, pl_module: L.LightningModule) -> None:
        if trainer.sanity_checking:
            return
        metrics = trainer.callback_metrics
        row = {"step": trainer.global_step, "wall_s": time.perf_counter() - self.start_wall,
               "cpu_s": cpu_seconds() - self.start_cpu}
        row |= {key: 100 * float(metrics[f"val/{key}"]) for key in _COLUMNS if f"val/{key}" in metrics}
        self.rows.append(row)
        print(f"[learning] step {row['step']}: AP {row.get('AP', float('nan')):.1f} after {row['wall_s']:.0f} s wall, "
              f"{row['cpu_s']:.0f} CPU s", flush=True)


def rule_based_ap(experiment: str, overrides: list[str], out: Path) -> dict[str, float]:
    """AP (%) of the configured rule-based extractor on the experiment's validation tiles, evaluated as
    ``python -m trailtr_pl.evaluate`` does (so with every grid setting the baseline is configured with;
    its ``metrics.json`` goes to ``out``)."""
    from hydra import compose
    from omegaconf import open_dict

    from trailtr_pl.evaluation import evaluate_split, report_evaluation

    cfg = compose("evaluate", overrides=[f"experiment={experiment}", *overrides, "model=rule_based"])
    with open_dict(cfg):
        cfg.paths.output_dir = str(out)
    evaluation = evaluate_split(cfg)
    report_evaluation(cfg, evaluation)
    return {key: 100 * value for key, value in evaluation.results.items() if key in _COLUMNS}


def format_table(rows: list[dict[str, float]], baseline: dict[str, float] | None) -> str:
    header = "| steps | wall s | CPU s | " + " | ".join(_COLUMNS) + " |"
    lines = [header, "|" + "---|" * (3 + len(_COLUMNS))]
    for row in rows:
        cells = [f"{row['step']:,}", f"{row['wall_s']:.0f}", f"{row['cpu_s']:.0f}"]
        cells += [f"{row[key]:.1f}" if key in row else "" for key in _COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    if baseline:
        cells = ["rule-based", "", ""] + [f"{baseline[key]:.1f}" if key in baseline else "" for key in _COLUMNS]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str]) -> None:
    from hydra import compose, initialize_config_dir
    from hydra.core.hydra_config import HydraConfig
    from hydra.utils import instantiate
    from omegaconf import open_dict

    from trailtr_pl.config import CONF_DIR, run_config
    from trailtr_pl.training_setup import (
        build_callbacks,
        build_loggers,
        build_seeded_run,
    )

    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.bench learning")
    parser.add_argument("--experiment", default="quickstart")
    parser.add_argument("--every", type=int, default=400, help="validate every this many optimiser steps")
    parser.add_argument("--no-baseline", action="store_true", help="skip the rule-based row")
    parser.add_argument("--out", default=None, help="run folder (default: outputs/bench/learning/<time>)")
    args, overrides = parser.parse_known_args(argv)

    with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
        cfg = compose("train", overrides=[f"experiment={args.experiment}", *overrides], return_hydra_config=True)
        out = Path(args.out or Path(cfg.paths.log_dir) / "bench" / "learning" / time.strftime("%Y-%m-%d_%H-%M-%S"))
        out.mkdir(parents=True, exist_ok=True)
        with open_dict(cfg):
            cfg.hydra.runtime.output_dir = str(out)
            cfg.paths.output_dir = str(out)
        HydraConfig.instance().set_config(cfg)
        baseline = None
        if not args.no_baseline:
            start = time.perf_counter()
            baseline = rule_based_ap(args.experiment, overrides, out / "rule_based")
            print(f"[learning] rule-based baseline: AP {baseline['AP']:.1f} ({time.perf_counter() - start:.0f} s)")
        # Seeded after the baseline's evaluation, which draws from the global RNG: the run starts as `train`'s does.
        datamodule, module = build_seeded_run(cfg)
        module.run_config = run_config(cfg)
        curve = LearningCurve()
        loggers = build_loggers(cfg)
        callbacks = [c for c in build_callbacks(cfg) if loggers or not isinstance(c, L.pytorch.callbacks.LearningRateMonitor)]
        trainer: L.Trainer = instantiate(cfg.trainer, callbacks=[*callbacks, curve], logger=loggers or False,
                                         val_check_interval=args.every, check_val_every_n_epoch=None)
        trainer.fit(module, datamodule=datamodule)
    if not curve.rows or curve.rows[-1]["step"] != trainer.global_step:
        trainer.validate(module, datamodule=datamodule, verbose=False)
    table = format_table(curve.rows, baseline)
    print(f"\n{args.experiment} {' '.join(overrides)} ({os.cpu_count()} CPUs, torch threads "
          f"{__import__('torch').get_num_threads()}):\n{table}")
    (out / "learning_curve.json").write_text(json.dumps({"rows": curve.rows, "rule_based": baseline,
                                                        "overrides": overrides, "experiment": args.experiment},
                                                       indent=2))
    (out / "learning_curve.md").write_text(table + "\n")
    print(f"[learning] table and rows written to {out}")
