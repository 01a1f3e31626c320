"""Train entry point: every config group option composes, fast_dev_run works, resuming continues."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.utils import instantiate
from omegaconf import OmegaConf

from fixtures_nuplan import LOG as LOG_NAME
from hydra_overrides import SMALL_TILE
from trailtr_pl.config import CONF_DIR
from trailtr_pl.grid import GridSpec
from trailtr_pl.train import train


def options(group: str) -> list[str]:
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def folder_run(tiny_town: Path, *extra: str) -> list[str]:
    return ["model=trailtr_small", "dataset=folder", f"dataset.path={tiny_town}", "++trainer.fast_dev_run=true",
            "trainer.accelerator=cpu", "logger=csv", *SMALL_TILE, *extra]


def test_bins_and_sigma_are_plain_keys(compose_cfg):
    cfg = compose_cfg(["bins=12", "sigma=4", "speed_channel=false"])
    assert GridSpec.from_mapping(cfg.model.net.grid).channels == 12
    assert cfg.data.bins == 12 and cfg.data.sigma == 4


@pytest.mark.parametrize("model", options("model"))
def test_fast_dev_run_every_model(compose_cfg, tiny_town, model):
    cfg = compose_cfg(folder_run(tiny_town, f"model={model}"))
    metrics = train(cfg)  # the rule-based extractor has nothing to train: train validates it
    assert "val/AP" in metrics and 0.0 <= metrics["val/AP"] <= 1.0
    record = json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())
    assert record["metrics"]["val/AP"] == metrics["val/AP"]


def test_metrics_record_the_commit_the_run_started_from(compose_cfg, tiny_town, monkeypatch):
    # A commit made while a long run trains must not be credited with its figures.
    import trailtr_pl.train as train_module

    head = {"commit": "start01"}
    build = train_module.build_seeded_run

    def build_then_commit(*args, **kwargs):
        built = build(*args, **kwargs)
        head["commit"] = "later02"  # someone commits once the run is under way
        return built

    monkeypatch.setattr(train_module, "git_commit", lambda: head["commit"])
    monkeypatch.setattr(train_module, "build_seeded_run", build_then_commit)
    cfg = compose_cfg(folder_run(tiny_town, "model.net.num_layers=1"))
    train(cfg)
    record = json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())
    assert record["git_commit"] == "start01"


def test_max_steps_inside_an_epoch_still_validates_at_the_end(compose_cfg, tiny_town):
    # Validation every 5 epochs, but training stops after 2 steps of the first: the run validates once at
    # the end, so metrics.json has val figures (Table 5's fixed-tile job had none before this).
    run = [a for a in folder_run(tiny_town, "model.net.num_layers=1") if "fast_dev_run" not in a]
    cfg = compose_cfg([*run, "+trainer.max_steps=2", "trainer.max_epochs=5", "trainer.check_val_every_n_epoch=5",
                       "data.tiles_per_epoch=16", "data.batch_size=2", "data.num_workers=0"])
    metrics = train(cfg)
    assert "val/AP" in metrics and 0.0 <= metrics["val/AP"] <= 1.0
    record = json.loads((Path(cfg.paths.output_dir) / "metrics.json").read_text())
    assert record["global_step"] == 2 and record["metrics"]["val/AP"] == metrics["val/AP"]


@pytest.mark.parametrize("logger", options("logger"))
def test_fast_dev_run_every_logger(compose_cfg, tiny_town, logger):
    cfg = compose_cfg(folder_run(tiny_town, f"logger={logger}", "model.net.num_layers=1"))
    train(cfg)
    if logger == "tensorboard":
        assert list(Path(cfg.paths.output_dir, "tensorboard").rglob("events.out.tfevents.*"))


@pytest.mark.parametrize("trainer", options("trainer"))
def test_every_trainer_composes(compose_cfg, trainer):
    cfg = compose_cfg([f"trainer={trainer}"])
    assert cfg.trainer._target_ == "lightning.pytorch.Trainer"


def test_fast_dev_run_cpu_trainer(compose_cfg, tiny_town):
    train(compose_cfg(folder_run(tiny_town, "trainer=cpu", "model.net.num_layers=1")))


@pytest.mark.parametrize("experiment", options("experiment"))
def test_fast_dev_run_every_experiment(compose_cfg, tiny_town, experiment):
    cfg = compose_cfg([f"experiment={experiment}", *folder_run(tiny_town)[1:]])
    assert 0.0 <= train(cfg)["val/AP"] <= 1.0


@pytest.mark.parametrize("sensor", options("sensor_source"))
def test_every_sensor_source_instantiates(compose_cfg, sensor):
    cfg = compose_cfg([f"sensor_source={sensor}"])
    model = instantiate(cfg.sensor_source)
    assert model.name == sensor


@pytest.mark.parametrize("dataset", [d for d in options("dataset") if d != "folder"])
def test_every_dataset_preset_resolves(compose_cfg, dataset):
    """Every preset resolves to split specs whose sources can be constructed (nothing is built here)."""
    cfg = compose_cfg([f"dataset={dataset}"])
    splits = OmegaConf.to_container(cfg.dataset.splits, resolve=True)
    assert {"train", "val"} <= set(splits)
    for spec in splits.values():
        if spec is not None:
            assert "_target_" in spec


@pytest.mark.parametrize("dataset", ["nuplan", "nuscenes", "nuscenes_geo", "av2", "commonroad"])
def test_missing_real_data_names_the_expected_root(compose_cfg, tmp_path, dataset):
    from trailtr_pl.prepare import prepare_from_config
    from trailtr_pl.sources.errors import RawDataNotFoundError

    cfg = compose_cfg([f"dataset={dataset}", f"paths.data_root={tmp_path / 'nowhere'}", "bins=6"])
    with pytest.raises(RawDataNotFoundError, match="nowhere"):
        prepare_from_config(cfg)


def test_resume_continues_the_step_count(compose_cfg, tiny_town, tmp_path):
    base = [o for o in folder_run(tiny_town, "model.net.num_layers=1") if "fast_dev_run" not in o]
    base += ["trainer.max_epochs=10", "++trainer.limit_val_batches=1", "trainer.log_every_n_steps=1",
             "callbacks.interrupt_checkpoint.every_n_steps=1"]
    first = compose_cfg([*base, "++trainer.max_steps=2"])
    train(first)
    last = Path(first.paths.output_dir) / "checkpoints" / "last.ckpt"
    assert last.exists()
    resumed = compose_cfg([*base, "++trainer.max_steps=4", "ckpt_path=last"])
    record_before = json.loads((Path(first.paths.output_dir) / "metrics.json").read_text())
    train(resumed)
    record_after = json.loads((Path(resumed.paths.output_dir) / "metrics.json").read_text())
    assert record_before["global_step"] == 2
    assert record_after["global_step"] == 4
    # The periodic and the validation checkpoints share one last.ckpt (no last-v1.ckpt beside it).
    assert sorted(p.name for p in last.parent.glob("last*.ckpt")) == ["last.ckpt"]


def _two_step_run(compose_cfg, tiny_town, *extra: str):
    base = [o for o in folder_run(tiny_town, "model.net.num_layers=1") if "fast_dev_run" not in o]
    base += ["trainer.max_epochs=10", "++trainer.limit_val_batches=1", "++trainer.max_steps=2", *extra]
    return compose_cfg(base)


def test_init_weights_fine_tunes_from_a_checkpoint(compose_cfg, tiny_town):
    import torch

    from trailtr_pl.checkpoint import load_checkpoint, load_initial_weights
    from trailtr_pl.config import grid_from_config
    from trailtr_pl.training_setup import build_seeded_run

    first = _two_step_run(compose_cfg, tiny_town)
    train(first)
    last = Path(first.paths.output_dir) / "checkpoints" / "last.ckpt"
    trained = {k[len("net."):]: v for k, v in load_checkpoint(last)["state_dict"].items() if k.startswith("net.")}

    other = _two_step_run(compose_cfg, tiny_town, "seed=7")
    _, module = build_seeded_run(other)
    before = module.net.state_dict()
    assert any(not torch.equal(before[k], trained[k]) for k in trained)  # another seed: other initial weights
    load_initial_weights(module.net, last, grid_from_config(other))
    after = module.net.state_dict()
    assert all(torch.equal(after[k], trained[k]) for k in trained)

    tuned = _two_step_run(compose_cfg, tiny_town, "seed=7", f"init_weights={last}")
    train(tuned)
    record = json.loads((Path(tuned.paths.output_dir) / "metrics.json").read_text())
    assert record["global_step"] == 2  # a new run of its own steps, not a resume at step 2
    assert record["config"]["init_weights"] == str(last)


def test_init_weights_refuses_another_grid_or_a_resume(compose_cfg, tiny_town):
    from trailtr_pl.errors import CheckpointError, ConfigError

    first = _two_step_run(compose_cfg, tiny_town)
    train(first)
    last = Path(first.paths.output_dir) / "checkpoints" / "last.ckpt"
    with pytest.raises(CheckpointError, match=r"another grid \(bins=6 there, 4 here"):
        train(_two_step_run(compose_cfg, tiny_town, "bins=4", f"init_weights={last}"))
    with pytest.raises(CheckpointError, match="does not fit this run's model"):
        train(_two_step_run(compose_cfg, tiny_town, "model.net.num_layers=2", f"init_weights={last}"))
    with pytest.raises(CheckpointError, match="no such checkpoint file"):
        train(_two_step_run(compose_cfg, tiny_town, f"init_weights={last.parent / 'missing.ckpt'}"))
    with pytest.raises(ConfigError, match="give one"):
        train(_two_step_run(compose_cfg, tiny_town, f"init_weights={last}", f"ckpt_path={last}"))


def test_ddp_two_cpu_processes(tiny_town, tmp_path):
    """Lightning DDP with the gloo backend across two CPU processes, for two steps."""
    command = [sys.executable, "-m", "trailtr_pl.train", "trainer=ddp", "trainer.accelerator=cpu", "trainer.devices=2",
               "trainer.sync_batchnorm=false", "++trainer.max_steps=2", "++trainer.limit_val_batches=1",
               "trainer.max_epochs=2", "model.net.num_layers=1",
               f"hydra.run.dir={tmp_path / 'ddp'}", f"paths.cache_dir={tmp_path / 'cache'}",
               *[o for o in folder_run(tiny_town) if "fast_dev_run" not in o]]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300,
                            env={**__import__("os").environ, "OMP_NUM_THREADS": "1"})
    assert result.returncode == 0, result.stderr[-3000:]
    record = json.loads((tmp_path / "ddp" / "metrics.json").read_text())
    assert record["global_step"] == 2
    assert "val/AP" in record["metrics"]


def test_missing_nuplan_is_a_message_not_a_traceback(tmp_path):
    """`python -m trailtr_pl.train dataset=nuplan bins=6` without the data: the expected root, no traceback."""
    command = [sys.executable, "-m", "trailtr_pl.train", "dataset=nuplan", "bins=6", "model=trailtr_small",
               f"paths.data_root={tmp_path / 'raw'}", f"hydra.run.dir={tmp_path / 'run'}",
               f"paths.cache_dir={tmp_path / 'cache'}", "logger=none"]
    result = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert result.returncode == 2
    assert f"nuPlan raw data not found at {tmp_path / 'raw' / 'nuplan'}" in result.stderr
    assert "paths.data_root" in result.stderr and "Traceback" not in result.stderr


def test_nuplan_preset_trains_on_a_release_in_the_real_schema(tmp_path, compose_cfg):
    """`dataset=nuplan bins=6` end to end on a fixture release: a devkit train log and a devkit val log."""
    from fixtures_nuplan import write_db, write_nuplan
    from trailtr_pl.sources.nuplan import shipped_logs

    root = write_nuplan(tmp_path / "raw" / "nuplan")
    val_log = shipped_logs("val")[0]
    write_db(root / "nuplan-v1.1" / "splits" / "val" / f"{val_log}.db", log=val_log)
    cfg = compose_cfg(["dataset=nuplan", "bins=6", f"paths.data_root={tmp_path / 'raw'}", "model=trailtr_small",
                       "dataset.splits.val.missing_logs=skip", "dataset.splits.train.lane_margin_m=100",
                       "dataset.splits.val.lane_margin_m=100", "++trainer.fast_dev_run=true", "logger=none",
                       *SMALL_TILE])
    metrics = train(cfg)
    assert GridSpec.from_mapping(cfg.model.net.grid).channels == 7 and 0.0 <= metrics["val/AP"] <= 1.0
    cache = Path(cfg.paths.cache_dir)
    [train_dir] = cache.glob("nuplan-train-*/us-ma-boston")
    [val_dir] = cache.glob("nuplan-val-*/us-ma-boston")
    from trailtr_pl.format import read_dataset

    assert set(read_dataset(train_dir).trails["recording"]) == {LOG_NAME}
    assert set(read_dataset(val_dir).trails["recording"]) == {val_log}


def _sim_nodes(node, path: str = "dataset") -> list[str]:
    """Config paths of every `sim:` block of a simulated preset (cross-style presets hold two)."""
    found = [f"{path}.sim"] if "sim" in node else []
    for key, value in node.items():
        if key != "splits" and OmegaConf.is_dict(value):
            found += _sim_nodes(value, f"{path}.{key}")
    return found


SIM_PRESETS = [d for d in options("dataset") if d.startswith("sim_")]


@pytest.mark.parametrize("dataset", [d if d == "sim_grid" else pytest.param(d, marks=pytest.mark.slow)
                                     for d in SIM_PRESETS])
def test_fast_dev_run_simulated_presets(compose_cfg, dataset):
    """Build the preset's towns for real (with one simulated minute of traffic) and train one step."""
    shorten = [f"{node}.{key}={value}" for node in _sim_nodes(compose_cfg([f"dataset={dataset}"]).dataset)
               for key, value in (("duration_s", 60), ("warmup_s", 30), ("num_egos", 4))]
    cfg = compose_cfg([f"dataset={dataset}", *shorten, "model=trailtr_small", "model.net.num_layers=1",
                       "++trainer.fast_dev_run=true", "trainer.accelerator=cpu", "logger=none", *SMALL_TILE])
    assert 0.0 <= train(cfg)["val/AP"] <= 1.0


@pytest.mark.parametrize("fused", [True, False])
def test_the_optimizer_is_adamw_with_a_slower_backbone_fused_or_not(fused):
    # The fused kernel is a speed switch only: both give AdamW's step and the backbone's lr factor.
    from types import SimpleNamespace

    import torch

    from trailtr_pl.lit_module import TrailTRModule

    class TinyNet(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.backbone = torch.nn.Linear(3, 3)
            self.head = torch.nn.Linear(3, 1)

    module = TrailTRModule(net=TinyNet(), criterion=None, grid=GridSpec(), lr=1e-3, backbone_lr_mult=0.1,
                           fused_optimizer=fused)
    module._trainer = SimpleNamespace(estimated_stepping_batches=10)
    optimizer = module.configure_optimizers()["optimizer"]
    assert isinstance(optimizer, torch.optim.AdamW) and optimizer.defaults["fused"] is fused
    head, backbone = optimizer.param_groups
    assert head["initial_lr"] == pytest.approx(1e-3) and backbone["initial_lr"] == pytest.approx(1e-4)
    assert head["params"] == list(module.net.head.parameters())
    assert backbone["params"] == list(module.net.backbone.parameters())
