"""Train TrailTR: ``python -m trailtr_pl.train [experiment=quickstart] [dataset=...] [bins=6] [sigma=2]``.

``train(cfg)`` does the work and returns the final metrics; ``main`` is only the Hydra wrapper, so tests
compose a config in-process and call ``train`` directly.
"""

from __future__ import annotations

import json
import shlex
import signal
import subprocess
import time
from pathlib import Path
from typing import Any

import lightning as L
from hydra.core.hydra_config import HydraConfig
from hydra.utils import instantiate
from lightning.pytorch.loggers import TensorBoardLogger
from lightning.pytorch.utilities.exceptions import SIGTERMException
from omegaconf import DictConfig

from trailtr_pl.checkpoint import load_checkpoint, load_initial_weights
from trailtr_pl.config import CONF_DIR, grid_from_config, run_config
from trailtr_pl.errors import CheckpointError, ConfigError, RunInterrupted
from trailtr_pl.interrupt import stop_on_signals, stop_requested
from trailtr_pl.settings import check_train
from trailtr_pl.training_setup import build_callbacks, build_loggers, build_seeded_run


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=CONF_DIR.parent, timeout=10).stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def run_overrides() -> list[str]:
    return list(HydraConfig.get().overrides.task) if HydraConfig.initialized() else []


def resolve_ckpt_path(ckpt_path: str | None, output_dir: Path) -> str | None:
    """``last`` means this run folder's last checkpoint (Lightning's own ``last`` needs a callback state)."""
    if ckpt_path != "last":
        return ckpt_path
    last = output_dir / "checkpoints" / "last.ckpt"
    if not last.exists():
        raise FileNotFoundError(f"ckpt_path=last but {last} does not exist; pass hydra.run.dir=<the interrupted "
                                f"run folder> to resume there, or ckpt_path=<path to a .ckpt>")
    return str(last)


def resume_command(output_dir: Path) -> str:
    """The command line that resumes this run from its ``last.ckpt``, in its own folder."""
    kept = [o for o in run_overrides() if not o.lstrip("+~").startswith(("ckpt_path=", "hydra.run.dir="))]
    return shlex.join(["python", "-m", "trailtr_pl.train", *kept, f"hydra.run.dir={output_dir}", "ckpt_path=last"])


def interrupted(signum: int, step: int, output_dir: Path) -> RunInterrupted:
    """The RunInterrupted to raise: the step reached, the checkpoint left and how to resume from it."""
    last = output_dir / "checkpoints" / "last.ckpt"
    if not last.is_file():
        return RunInterrupted(signum=signum, step=step, hint="nothing to resume from; start the run again")
    return RunInterrupted(signum=signum, step=step, checkpoint=last, hint=f"resume with: {resume_command(output_dir)}")


def scalar_metrics(metrics: dict[str, Any]) -> dict[str, float]:
    return {k: float(v) for k, v in metrics.items() if getattr(v, "numel", lambda: 1)() == 1}


def train(cfg: DictConfig) -> dict[str, float]:
    """Fit (and optionally test) the configured model; write ``metrics.json`` into the run folder. A model
    with nothing to learn (``model.criterion: null``, the rule-based baseline) is validated (and tested)
    on the same tiles instead, so sweeps can hold it as a row."""
    start = time.perf_counter()
    commit = git_commit()  # the code the run starts from, not whatever HEAD is when it ends
    check_train(cfg)
    grid = grid_from_config(cfg)  # before anything is written or read: a bad grid value is one error line
    init_weights = cfg.get("init_weights")
    if init_weights and cfg.get("ckpt_path"):
        raise ConfigError(f"init_weights={init_weights} and ckpt_path={cfg.ckpt_path}: give one; ckpt_path resumes "
                          f"a run (weights, optimiser, step), init_weights starts a new one from a checkpoint's weights")
    if init_weights and cfg.model.get("criterion") is None:
        raise ConfigError(f"init_weights={init_weights}: the model {cfg.model.net._target_} has nothing to learn")
    if init_weights and not Path(init_weights).is_file():  # before the data is prepared, which can take minutes
        raise CheckpointError(f"init_weights={init_weights}: no such checkpoint file")
    output_dir = Path(cfg.paths.output_dir)
    output_dir.mkdir(parents=True, exist_ok=True)
    datamodule, module = build_seeded_run(cfg, grid)
    module.run_config = run_config(cfg)
    if init_weights:
        load_initial_weights(module.net, init_weights, grid)
        print(f"[train] network weights from {init_weights}; optimiser, schedule and step count start afresh")
    loggers = build_loggers(cfg)
    trainer: L.Trainer = instantiate(cfg.trainer, callbacks=build_callbacks(cfg), logger=loggers or False)
    ckpt_path = resolve_ckpt_path(cfg.get("ckpt_path"), output_dir)
    if ckpt_path is not None:
        load_checkpoint(ckpt_path)  # refuses a missing, foreign or code-carrying file with a clear CheckpointError
    with stop_on_signals(what="train"):
        try:
            if module.criterion is None:  # nothing to learn (rule-based): validate it on the run's tiles
                trainer.validate(module, datamodule=datamodule)
                metrics = scalar_metrics(trainer.callback_metrics)
                if stop_requested() is None and cfg.get("test"):
                    trainer.test(module, datamodule=datamodule)
                    metrics |= scalar_metrics(trainer.callback_metrics)
            else:
                trainer.fit(module, datamodule=datamodule, ckpt_path=ckpt_path, weights_only=True)
                metrics = scalar_metrics(trainer.callback_metrics)
                if stop_requested() is None and "val/AP" not in metrics and "val" in getattr(datamodule, "datasets", {}):
                    # max_steps ended training inside an epoch, before its validation: validate once at the end
                    trainer.validate(module, datamodule=datamodule)
                    metrics |= scalar_metrics(trainer.callback_metrics)
                if stop_requested() is None and cfg.get("test"):
                    best = getattr(trainer.checkpoint_callback, "best_model_path", "") or None
                    trainer.test(module, datamodule=datamodule, ckpt_path=best if best else None, weights_only=True)
                    metrics |= scalar_metrics(trainer.callback_metrics)
        except RunInterrupted as error:
            raise interrupted(error.signum, trainer.global_step, output_dir) from None
        except SIGTERMException:  # Lightning's own SIGTERM stop (end of an epoch, or inside validation)
            raise interrupted(signal.SIGTERM, trainer.global_step, output_dir) from None
        if stop_requested() is not None:  # the signal came when no step was left to stop at
            raise interrupted(stop_requested(), trainer.global_step, output_dir)

    wall = time.perf_counter() - start
    hparams = run_config(cfg, resolve=False)
    record = {"metrics": metrics, "wall_seconds": round(wall, 1), "overrides": run_overrides(),
              "git_commit": commit, "global_step": trainer.global_step, "config": hparams}
    if trainer.is_global_zero:
        (output_dir / "metrics.json").write_text(json.dumps(record, indent=2, default=str))
        for logger in loggers:
            # One hparams entry per run, with its final AP, so multirun jobs line up in TensorBoard.
            flat = {"bins": cfg.bins, "sigma": cfg.data.sigma, "speed_channel": cfg.speed_channel,
                    "dataset": cfg.dataset.name, "sensor_source": cfg.sensor_source.name,
                    "overrides": " ".join(run_overrides()) or "(none)"}
            final = {"hp/AP": metrics.get("val/AP", float("nan")),
                     "hp/AP_directed": metrics.get("val/AP_directed", float("nan"))}
            if isinstance(logger, TensorBoardLogger):
                logger.log_hyperparams(flat, metrics=final)
            else:
                logger.log_hyperparams(flat)
            logger.finalize("success")
        print(f"[train] metrics and config written to {output_dir / 'metrics.json'}")
    return metrics


def _main() -> None:
    from trailtr_pl.cli import hydra_entry

    hydra_entry("train", lambda cfg: train(cfg).get("val/AP"))


if __name__ == "__main__":
    _main()
