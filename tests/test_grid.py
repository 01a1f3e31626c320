"""The GridSpec: one validated owner of the tile grid, from config to checkpoint to map."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from hydra_overrides import SMALL_TILE
from test_mapping_predict import _compose, _dataset
from trailtr_pl.config import grid_from_config
from trailtr_pl.errors import ConfigError
from trailtr_pl.grid import PAPER_GRID, GridSpec


def test_paper_grid_and_its_derived_values():
    assert PAPER_GRID.shape == (100, 200) and PAPER_GRID.channels == 7
    assert PAPER_GRID.metres_per_unit == PAPER_GRID.tile_size_m == (60.0, 30.0)
    assert GridSpec(bins=4, speed_channel=False).channels == 4
    assert GridSpec(tile_width_m=30, tile_height_m=15, resolution_m=0.5).shape == (30, 60)


@pytest.mark.parametrize(("changes", "message"), [
    ({"bins": 0}, r"bins=0: expected an integer >= 1"),
    ({"sigma": -1}, r"sigma=-1: expected a finite number >= 0.0"),
    ({"resolution_m": 0}, r"resolution_m=0: expected a finite number > 0.0"),
    ({"num_points": 1}, r"num_points=1: expected an integer >= 2"),
    ({"normalise": "sqrt"}, r"normalise='sqrt': expected one of none, log1p"),
    ({"speed_scale_mps": 0.0}, r"speed_scale_mps=0.0: expected a finite number > 0.0"),
    ({"speed_channel": "yes"}, r"speed_channel='yes': expected true or false"),
    ({"trail_interval_s": 0}, r"trail_interval_s=0: expected a finite number > 0.0 or null"),
])
def test_bad_values_are_refused_with_the_field_named(changes, message):
    with pytest.raises(ConfigError, match=message):
        GridSpec(**changes)


def test_the_config_defaults_are_the_paper_grid(compose_cfg):
    """Before, the data module's and rasteriser's sigma default (1.0) disagreed with train.yaml's 2.0."""
    cfg = compose_cfg(["profile=paper"])
    assert grid_from_config(cfg) == PAPER_GRID
    cfg = compose_cfg(["bins=12", "sigma=4", "speed_channel=false", "data.resolution_m=0.5", "data.num_points=8"])
    assert grid_from_config(cfg) == PAPER_GRID.replace(bins=12, sigma=4.0, speed_channel=False, resolution_m=0.5,
                                                       num_points=8)


def test_a_bad_grid_value_fails_before_any_data_is_built(compose_cfg, tmp_path):
    from trailtr_pl.train import train

    missing = tmp_path / "no_such_dataset"
    cfg = compose_cfg(["model=trailtr_small", "dataset=folder", f"dataset.path={missing}", "logger=none",
                       "data.speed_scale_mps=0"])
    with pytest.raises(ConfigError, match=r"data\.speed_scale_mps=0: expected a finite number > 0\.0"):
        train(cfg)
    assert not missing.exists() and not Path(cfg.paths.cache_dir).exists()


def test_changing_data_num_points_alone_trains(compose_cfg, tiny_town):
    """The network's m and the ground truth's m are one value: changing it alone still trains."""
    from trailtr_pl.train import train
    from trailtr_pl.training_setup import build_module

    overrides = ["model=trailtr_small", "model.net.num_layers=1", "dataset=folder", f"dataset.path={tiny_town}",
                 "++trainer.fast_dev_run=true", "trainer.accelerator=cpu", "logger=none", *SMALL_TILE,
                 "data.num_points=8"]
    cfg = compose_cfg(overrides)
    assert build_module(cfg).net.point_embed.num_embeddings == 8
    metrics = train(cfg)
    assert torch.isfinite(torch.tensor(metrics["train/loss"]))


def _predict(tmp_path: Path, data: Path, out: Path, *extra: str) -> dict:
    from trailtr_pl import predict

    cfg = _compose("predict", ["model=rule_based", "model.grid_sigma=null", "dataset=folder", f"dataset.path={data}",
                               f"out={out}", "progress=false", f"paths.log_dir={tmp_path / 'logs'}", "logger=none",
                               *extra])
    [summary] = predict.run(cfg)
    return summary


def test_changing_sigma_invalidates_a_map_update_of_a_config_built_network(tmp_path):
    """Before, the fingerprint of a network built from config hashed only ``model.net``: a map made with
    sigma=1 was "updated" with sigma=2 without re-inferring a single tile."""
    data = _dataset(tmp_path / "road")
    first = _predict(tmp_path, data, tmp_path / "a", "sigma=1")
    same = _predict(tmp_path, data, tmp_path / "b", "sigma=1", f"update={tmp_path / 'a'}")
    assert first["tiles"] > 0 and same["tiles_inferred"] == 0
    other = _predict(tmp_path, data, tmp_path / "c", "sigma=2", f"update={tmp_path / 'a'}")
    assert other["tiles_inferred"] == other["tiles"] == first["tiles"]


def test_checkpoints_written_before_the_grid_spec_still_load(compose_cfg, tiny_town, tmp_path):
    """A checkpoint of the previous layout (grid values as data keys and in the network's own config)
    rebuilds the same network on the same grid."""
    from trailtr_pl.checkpoint import load_checkpoint, load_trained
    from trailtr_pl.train import train

    cfg = compose_cfg(["model=trailtr_small", "model.net.num_layers=1", "dataset=folder", f"dataset.path={tiny_town}",
                       "trainer.accelerator=cpu", "logger=none", "bins=4", "sigma=1.5", "data.num_points=12",
                       "++trainer.max_steps=1", "trainer.max_epochs=1", "++trainer.limit_val_batches=1", *SMALL_TILE])
    train(cfg)
    new = Path(cfg.paths.output_dir) / "checkpoints" / "last.ckpt"
    checkpoint = load_checkpoint(new)
    config = checkpoint["trailtr_config"]
    grid = GridSpec.from_mapping(config.pop("grid"))
    net_cfg = config["model"]["net"]
    net_cfg.pop("grid")
    net_cfg.update(in_channels=grid.channels, num_points=grid.num_points, direction_channels=grid.bins,
                   tile_size_m=[grid.tile_width_m, grid.tile_height_m])
    old = tmp_path / "old.ckpt"
    torch.save(checkpoint, old)

    (net_new, grid_new, _), (net_old, grid_old, _) = load_trained(new), load_trained(old)
    assert grid_old == grid_new == GridSpec(tile_width_m=30.0, tile_height_m=15.0, resolution_m=0.5, bins=4,
                                            sigma=1.5, num_points=12)
    x = torch.rand(1, grid.channels, *grid.shape)
    with torch.no_grad():
        torch.testing.assert_close(net_old(x)["pred_points"], net_new(x)["pred_points"])

    net_cfg["in_channels"] = grid.channels + 1
    torch.save(checkpoint, old)
    from trailtr_pl.errors import CheckpointError

    with pytest.raises(CheckpointError, match=r"model\.net\.in_channels=6 disagrees with its grid \(5\)"):
        load_trained(old)


def test_only_the_grid_spec_carries_a_default_tile_size_resolution_or_num_points():
    """Issue #14: signatures and dataclass fields in src/ take the tile size, resolution and points per line
    from a GridSpec their caller passes, never a default of their own (nor the paper grid's, however spelt).
    Entry points (the CLIs, bench/) may choose ``PAPER_GRID`` in their bodies: a value, not a default."""
    import ast

    import trailtr_pl

    sized = {"tile_width_m", "tile_height_m", "width_m", "height_m", "resolution_m", "mask_resolution",
             "num_points", "tile_size_m", "grid"}
    grid_fields = {"tile_width_m", "tile_height_m", "resolution_m", "num_points", "tile_size_m"}

    def paper(node: ast.AST) -> bool:
        return any(isinstance(n, ast.Name) and n.id == "PAPER_GRID" for n in ast.walk(node))

    def paper_or_size(node: ast.AST) -> bool:  # PAPER_GRID, or any grid's (an alias's) tile size
        return paper(node) or any(isinstance(n, ast.Attribute) and n.attr in grid_fields for n in ast.walk(node))

    src = Path(trailtr_pl.__file__).parent
    found = []
    for path in sorted(src.rglob("*.py")):
        if path == src / "grid.py":  # GridSpec's own defaults: the one place they are written down
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            defaults: list[tuple[str, ast.AST]] = []
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                args = node.args
                positional = args.posonlyargs + args.args
                defaults += [(a.arg, d) for a, d in zip(positional[len(positional) - len(args.defaults):],
                                                        args.defaults, strict=True)]
                defaults += [(a.arg, d) for a, d in zip(args.kwonlyargs, args.kw_defaults, strict=True) if d]
            elif isinstance(node, ast.ClassDef):  # dataclass fields
                defaults += [(s.target.id, s.value) for s in node.body if isinstance(s, ast.AnnAssign)
                             and isinstance(s.target, ast.Name) and s.value is not None]
            elif isinstance(node, ast.BoolOp) and paper(node):  # ``grid or PAPER_GRID``
                found.append(f"{path.relative_to(src)}:{node.lineno}: {ast.unparse(node)}")
            for name, default in defaults:
                plain_none = isinstance(default, ast.Constant) and default.value is None
                if (name in sized and not plain_none) or paper_or_size(default):
                    found.append(f"{path.relative_to(src)}:{default.lineno}: {name}={ast.unparse(default)}")
    assert not found, "defaults of the tile grid outside GridSpec:\n" + "\n".join(found)
