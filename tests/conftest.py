"""Shared fixtures: a tiny synthetic trail dataset and in-process Hydra composition."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, open_dict

from hydra_overrides import SMALL_TILE  # noqa: F401  (re-exported for the fixtures' users)
from trailtr_pl.config import CONF_DIR

SHARED = Path(__file__).resolve().parents[2] / "shared"


@pytest.fixture(scope="session")
def tiny_town(tmp_path_factory) -> Path:
    """A folder of two small synthetic towns in the trail format (two-way road grids with traffic)."""
    from trailtr_pl.format import write_dataset
    from trailtr_pl.synthetic import road_grid_dataset

    root = tmp_path_factory.mktemp("tiny_town")
    for k in range(2):
        meta, trails, lanes = road_grid_dataset(np.random.default_rng(k), blocks=2, block_m=40.0, trails=30,
                                                dt=0.2, name=f"town{k}")
        write_dataset(root / f"town{k}", meta, trails, lanes)
    return root


@pytest.fixture()
def compose_cfg(tmp_path) -> Callable[..., DictConfig]:
    """Compose a primary config in-process, as the Hydra app would, with outputs in tmp_path."""

    def _compose(overrides: list[str], config_name: str = "train") -> DictConfig:
        GlobalHydra.instance().clear()
        with initialize_config_dir(str(CONF_DIR), version_base="1.3"):
            cfg = compose(config_name, overrides=overrides, return_hydra_config=True)
        with open_dict(cfg):
            cfg.hydra.runtime.output_dir = str(tmp_path / "run")
            cfg.paths.cache_dir = str(tmp_path / "cache")
        HydraConfig.instance().set_config(cfg)
        return cfg

    yield _compose
    GlobalHydra.instance().clear()


@pytest.fixture()
def staging_rename_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """Make the final rename of an atomic write's staging folder (``.<name>.tmp-<hex>``) fail."""
    real_rename = Path.rename

    def rename_failing_for_staging(self: Path, target: Path) -> Path:
        if ".tmp-" in self.name:
            raise OSError("rename refused")
        return real_rename(self, target)

    monkeypatch.setattr(Path, "rename", rename_failing_for_staging)
