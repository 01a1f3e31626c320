"""The parts of a training run, built from its composed config: the data module (which prepares the
dataset), the LightningModule, the callbacks and the loggers.

``train`` and the benchmarks that train (``bench train``, ``bench learning``) build their runs from here,
so no entry point imports another.
"""

from __future__ import annotations

from functools import partial
from typing import Any

import lightning as L
from hydra.utils import instantiate
from omegaconf import DictConfig

from trailtr_pl.config import build_datamodule, grid_from_config, instantiate_with_grid
from trailtr_pl.dataset_cache import prepare_from_config
from trailtr_pl.grid import GridSpec


def build_training_datamodule(cfg: DictConfig, grid: GridSpec | None = None) -> L.LightningDataModule:
    """The DataModule of ``cfg.data`` on ``grid`` (default: the config's), which prepares ``cfg.dataset`` in
    ``prepare_data``."""
    return build_datamodule(cfg, grid or grid_from_config(cfg), prepare_fn=partial(prepare_from_config, cfg))


def build_module(cfg: DictConfig, grid: GridSpec | None = None) -> L.LightningModule:
    """The LightningModule: network, criterion and metric all on the run's one ``grid`` (default: the config's)."""
    grid = grid or grid_from_config(cfg)
    # Plain containers (not ListConfig) in hyperparameters keep checkpoints loadable with weights_only=True.
    # No criterion (the rule-based baseline): nothing to learn, and ``train`` only validates the model.
    criterion = None if cfg.model.get("criterion") is None else instantiate_with_grid(cfg.model.criterion, grid)
    return instantiate_with_grid(cfg.module, grid, net=instantiate_with_grid(cfg.model.net, grid),
                                 criterion=criterion)


def build_seeded_run(cfg: DictConfig, grid: GridSpec | None = None) -> tuple[L.LightningDataModule, L.LightningModule]:
    """Seed everything with ``cfg.seed``, then build the data module and the module, in that order.

    The module's initial weights come from the global RNG, so anything that draws from it beforehand
    (an evaluation, a data loader's first iterator) would give a different model from the same seed.
    ``train`` and ``bench learning`` both start their runs here, so the benchmark trains exactly the
    model that ``train`` trains.
    """
    L.seed_everything(cfg.seed, workers=True)
    grid = grid or grid_from_config(cfg)
    return build_training_datamodule(cfg, grid), build_module(cfg, grid)


def build_callbacks(cfg: DictConfig) -> list[L.Callback]:
    return [instantiate(spec) for spec in (cfg.get("callbacks") or {}).values() if spec is not None]


def build_loggers(cfg: DictConfig) -> list[Any]:
    return [instantiate(spec) for spec in (cfg.get("logger") or {}).values() if spec is not None]
