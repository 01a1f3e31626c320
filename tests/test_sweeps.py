"""Every paper-table sweep composes, and each of its jobs runs under fast_dev_run."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import OmegaConf

from hydra_overrides import SMALL_TILE
from trailtr_pl.config import CONF_DIR
from trailtr_pl.train import train

SWEEPS = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml") if not p.stem.startswith("quickstart"))


def sweep_jobs(compose_cfg, sweep: str) -> list[list[str]]:
    """The override list of every job of a sweep, expanded with Hydra's own parser."""
    cfg = compose_cfg([f"experiment={sweep}"])
    assert cfg.hydra.mode.name == "MULTIRUN"
    params = [f"{key}={value}" for key, value in cfg.hydra.sweeper.params.items()]
    parsed = OverridesParser.create().parse_overrides(params)
    jobs: list[list[str]] = [[]]
    for override in parsed:
        values = list(override.sweep_string_iterator()) if override.is_sweep_override() else [override.get_value_element_as_str()]
        jobs = [job + [f"{override.get_key_element()}={v}"] for job in jobs for v in values]
    return jobs


@pytest.mark.parametrize("sweep", SWEEPS)
def test_sweep_jobs_run_under_fast_dev_run(compose_cfg, tiny_town, sweep):
    jobs = sweep_jobs(compose_cfg, sweep)
    assert len(jobs) >= 2
    for job in jobs:
        if job[0].startswith("dataset="):
            # The simulated towns are not built here: check the preset resolves, then run on the tiny town.
            resolved = OmegaConf.to_container(compose_cfg([f"experiment={sweep}", *job]).dataset.splits, resolve=True)
            assert {"train", "val"} <= set(resolved)
            job = []
        cfg = compose_cfg([f"experiment={sweep}", *job, "dataset=folder", f"dataset.path={tiny_town}",
                           "++trainer.fast_dev_run=true", "logger=none", "hydra.mode=RUN", *SMALL_TILE])
        assert 0.0 <= train(cfg)["val/AP"] <= 1.0


@pytest.mark.parametrize("profile", ["quick", "paper"])
def test_profiles_compose(compose_cfg, profile):
    cfg = compose_cfg(["experiment=table3_sigma", f"profile={profile}"])
    assert cfg.model.net.backbone == {"quick": "resnet18", "paper": "resnet50"}[profile]


@pytest.mark.parametrize("launcher", ["joblib", "submitit_slurm"])
def test_launchers_compose(compose_cfg, launcher):
    if launcher.startswith("submitit"):
        pytest.importorskip("hydra_plugins.hydra_submitit_launcher", reason="install the [slurm] extra")
    cfg = compose_cfg(["experiment=table5_augmentation", f"hydra/launcher={launcher}"])
    assert "Launcher" in cfg.hydra.launcher._target_


def test_multirun_subprocess_writes_a_summary(tiny_town, tmp_path):
    """A real two-job multirun: each job writes metrics.json and the callback writes the summary table."""
    sweep_dir = tmp_path / "sweep"
    results = tmp_path / "results.md"
    command = [sys.executable, "-m", "trailtr_pl.train", "experiment=table5_augmentation", "dataset=folder",
               f"dataset.path={tiny_town}", "++trainer.fast_dev_run=true", "logger=none",
               f"hydra.sweep.dir={sweep_dir}", f"paths.cache_dir={tmp_path / 'cache'}",
               f"++hydra.callbacks.summarize.out={results}", *SMALL_TILE]
    run = subprocess.run(command, capture_output=True, text=True, timeout=300,
                         env={**__import__("os").environ, "OMP_NUM_THREADS": "1"})
    assert run.returncode == 0, run.stderr[-3000:]
    metrics = sorted(sweep_dir.glob("*/metrics.json"))
    assert len(metrics) == 2
    assert all("val/AP" in json.loads(p.read_text())["metrics"] for p in metrics)
    table = results.read_text()
    assert "data.augment" in table and table.count("\n|") >= 3
    assert Path(str(results).replace(".md", ".png")).exists()
