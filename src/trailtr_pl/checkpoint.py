"""Rebuild a trained network from a checkpoint alone.

``train`` stores the resolved run config in every checkpoint (key ``trailtr_config``), so ``evaluate``
and ``predict`` need nothing but the ``.ckpt`` file to know the architecture and the ``GridSpec`` (tile
geometry, trail grid, points per line) the network was trained with. The config's ``grid`` node holds
the GridSpec; checkpoints written before it existed carry the same values as ``data`` keys (bins, sigma,
resolution_m, tile_width_m, ...) and the network's own ``in_channels`` / ``num_points`` /
``tile_size_m``, which ``checkpoint_grid`` and ``load_net`` read instead.

``load_model`` is the one way the entry points (``evaluate``, ``predict``, the benchmarks) get a network:
from a checkpoint, or built from the config (the rule-based baseline, or random weights for timing).

Checkpoints are read with ``torch.load(weights_only=True)``: tensors, numbers, strings and plain
containers only (all a ``train`` checkpoint holds), so a crafted file cannot run code while it loads.
"""

from __future__ import annotations

import hashlib
import json
import pickle
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from torch import nn

from trailtr_pl.errors import CheckpointError, ConfigError
from trailtr_pl.grid import GRID_FIELDS, GridSpec

__all__ = ["CheckpointError", "checkpoint_grid", "inference_overrides", "load_checkpoint", "load_initial_weights",
           "load_model", "load_net", "load_trained"]

# Network arguments of checkpoints written before the GridSpec: the grid now gives them.
_LEGACY_NET_KEYS = ("in_channels", "num_points", "direction_channels", "tile_size_m")


def load_checkpoint(ckpt_path: str | Path) -> dict[str, Any]:
    """The checkpoint dict, unpickled with ``weights_only=True``; CheckpointError for anything else."""
    path = Path(ckpt_path)
    if not path.is_file():
        raise CheckpointError(f"checkpoint {path} does not exist")
    try:
        checkpoint = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as error:
        raise CheckpointError(f"checkpoint {path} holds objects other than tensors and plain data; refusing to "
                              f"unpickle it (that could run arbitrary code): {_refused_global(error)}") from None
    except Exception as error:  # torch raises several types for truncated or foreign files
        raise CheckpointError(f"checkpoint {path} cannot be read: {error}") from error
    if not isinstance(checkpoint, dict):
        raise CheckpointError(f"checkpoint {path} holds a {type(checkpoint).__name__}, not a checkpoint dict")
    return checkpoint


def _refused_global(error: Exception) -> str:
    """The line of torch's weights-only refusal that names the refused object."""
    lines = [line.strip() for line in str(error).splitlines() if line.strip()]
    named = [line for line in lines if "GLOBAL" in line or "global" in line or "Unsupported" in line]
    return (named or lines or [type(error).__name__])[0]


def load_checkpoint_config(ckpt_path: str | Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Return (run config, checkpoint dict) of a ``train`` checkpoint."""
    path = Path(ckpt_path)
    checkpoint = load_checkpoint(path)
    config = checkpoint.get("trailtr_config")
    if not isinstance(config, dict) or "model" not in config:
        raise CheckpointError(f"checkpoint {path} has no `trailtr_config`; it was not written by trailtr_pl.train")
    return config, checkpoint


# Network arguments that only change inference-time post-processing, so a trained network may be run
# with other values than it was trained with (``evaluate +inference.ridge_search_m=1.0``).
INFERENCE_OPTIONS = ("nms_distance_m", "support_scale", "ridge_search_m", "ridge_rescore", "ridge_nearest_ratio",
                     "ridge_fill_gaps", "spacing_penalty", "tile_score_power", "half_turn_ensemble", "half_turn_pair_m")
# GridSpec fields that only change how the input trails are read, not the grid's shape or meaning, so
# they too may differ at inference: ``+inference.trail_interval_s=0.5`` thins a 10 Hz recording to the
# simulation's sampling for a checkpoint trained before the setting existed.
INFERENCE_GRID_OPTIONS = ("trail_interval_s",)


def inference_overrides(cfg: Any) -> dict[str, Any]:
    """The ``inference`` mapping of an evaluate / predict config as a plain dict ({} when absent)."""
    from omegaconf import OmegaConf

    inference = cfg.get("inference")
    return dict(OmegaConf.to_container(inference, resolve=True)) if inference else {}


def checkpoint_grid(config: Mapping[str, Any]) -> GridSpec:
    """The GridSpec of a checkpoint's run config: its ``grid`` node, or (older checkpoints) its ``data`` keys."""
    node = config.get("grid")
    values = node if isinstance(node, Mapping) else config.get("data", {})
    return GridSpec.from_mapping({k: values[k] for k in GRID_FIELDS if k in values})


def _legacy_net_arguments(net_cfg: dict[str, Any], grid: GridSpec, path: str | Path) -> dict[str, Any]:
    """Drop the grid values an older checkpoint's network config carries itself, after checking that
    they agree with its grid (they were interpolated from the same keys)."""
    expected = {"in_channels": grid.channels, "num_points": grid.num_points, "direction_channels": grid.bins,
                "tile_size_m": list(grid.tile_size_m)}
    for key in _LEGACY_NET_KEYS:
        if key in net_cfg:
            value = net_cfg.pop(key)
            given = [float(v) for v in value] if key == "tile_size_m" else value
            if given is not None and given != expected[key]:
                raise CheckpointError(f"checkpoint {path}: model.net.{key}={value} disagrees with its grid "
                                      f"({expected[key]})")
    return net_cfg


def _network_state(checkpoint: Mapping[str, Any]) -> dict[str, torch.Tensor]:
    """The network's own state dict inside a LightningModule checkpoint (its ``net.`` entries, unprefixed)."""
    prefix = "net."
    return {k[len(prefix):]: v for k, v in checkpoint["state_dict"].items() if k.startswith(prefix)}


def load_net(ckpt_path: str | Path, inference: Mapping[str, Any] | None = None) -> tuple[nn.Module, dict[str, Any]]:
    """The trained network in eval mode, and the run config it was trained with (``checkpoint_grid`` of it
    is the network's GridSpec, also for checkpoints written before the GridSpec existed).

    ``inference`` overrides post-processing arguments (keys of ``INFERENCE_OPTIONS``; null switches one off)
    and the grid's ``INFERENCE_GRID_OPTIONS``; the returned config records the values the network now runs with.
    """
    from trailtr_pl.config import instantiate_with_grid

    config, checkpoint = load_checkpoint_config(ckpt_path)
    for key, value in (inference or {}).items():
        if key in INFERENCE_GRID_OPTIONS:
            GridSpec.from_mapping({key: value}, keys={key: f"inference.{key}"})  # a bad value names inference.<key>
            # Older checkpoints have no grid node: their GridSpec is read from the data keys.
            node = config["grid"] if isinstance(config.get("grid"), dict) else config.setdefault("data", {})
            node[key] = value
            continue
        if key not in INFERENCE_OPTIONS:
            raise CheckpointError(f"inference.{key}: not an inference-time option; choose from "
                                  f"{', '.join(INFERENCE_OPTIONS + INFERENCE_GRID_OPTIONS)}")
        if config["model"]["net"].get("_target_", "").rsplit(".", 1)[-1] != "TrailTR":
            raise CheckpointError(f"inference.{key}: the checkpoint's network "
                                  f"{config['model']['net'].get('_target_')} has no post-processing options")
        config["model"]["net"][key] = value
    grid = checkpoint_grid(config)
    net_cfg = _legacy_net_arguments(dict(config["model"]["net"]), grid, ckpt_path)
    net: nn.Module = instantiate_with_grid(net_cfg, grid)
    state = _network_state(checkpoint)
    missing, unexpected = net.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointError(f"checkpoint {ckpt_path} does not fit its own config: missing {missing[:5]}, "
                              f"unexpected {unexpected[:5]}")
    return net.eval(), config


def load_initial_weights(net: nn.Module, ckpt_path: str | Path, grid: GridSpec) -> None:
    """Copy a ``train`` checkpoint's network weights into ``net`` (in place), to fine-tune from them.

    Only the weights travel: the optimiser, the schedule and the step count start afresh. The checkpoint
    must have been trained on the same grid (channels, resolution, points per line mean the same) and
    its network must have the same parameters; either mismatch is a CheckpointError naming the values.
    """
    config, checkpoint = load_checkpoint_config(ckpt_path)
    trained_grid = checkpoint_grid(config)
    differing = {name: (getattr(trained_grid, name), getattr(grid, name)) for name in GRID_FIELDS
                 if name not in INFERENCE_GRID_OPTIONS and getattr(trained_grid, name) != getattr(grid, name)}
    if differing:
        listed = ", ".join(f"{name}={old!r} there, {new!r} here" for name, (old, new) in differing.items())
        raise CheckpointError(f"init_weights={ckpt_path}: trained on another grid ({listed})")
    state = _network_state(checkpoint)
    own = net.state_dict()
    missing = sorted(set(own) - set(state))
    unexpected = sorted(set(state) - set(own))
    reshaped = sorted(k for k in set(own) & set(state) if own[k].shape != state[k].shape)
    if missing or unexpected or reshaped:
        raise CheckpointError(f"init_weights={ckpt_path}: its network does not fit this run's model "
                              f"(missing {missing[:5]}, unexpected {unexpected[:5]}, other shapes {reshaped[:5]})")
    net.load_state_dict(state)


def load_trained(ckpt_path: str | Path, inference: Mapping[str, Any] | None = None) -> tuple[nn.Module, GridSpec, str]:
    """(trained network in eval mode, its GridSpec, model id) of a checkpoint; the id names the file and the
    ``inference`` overrides (other post-processing draws other lines: map tiles made without them are stale)."""
    net, run_config = load_net(ckpt_path, inference)
    stat = Path(ckpt_path).stat()
    model_id = f"ckpt:{Path(ckpt_path).resolve()}:{stat.st_size}:{stat.st_mtime_ns}"
    if inference:
        model_id += ":" + json.dumps(dict(inference), sort_keys=True)
    return net, checkpoint_grid(run_config), model_id


def load_model(cfg: Any, *, app: str, require_ckpt: bool = False) -> tuple[nn.Module, GridSpec, str]:
    """(network in eval mode, the GridSpec it expects, model id) for an entry point's config.

    With ``ckpt``: the trained network, its grid from the checkpoint (whatever the current config says)
    and an id of the file and of the ``inference`` overrides (other post-processing draws other lines).
    Without: ``cfg.model.net`` on the config's grid. A model with a criterion is a learned one; without a
    checkpoint it has random weights, which ``require_ckpt`` refuses (``evaluate``) and which is otherwise
    only worth a warning (``predict`` for timing). The id names the network config; the map fingerprint
    adds the GridSpec itself.
    """
    from omegaconf import OmegaConf

    from trailtr_pl.config import grid_from_config, grid_sigma_note, instantiate_with_grid

    if cfg.get("ckpt"):
        return load_trained(cfg.ckpt, inference_overrides(cfg))
    if cfg.model.get("criterion") is not None:
        if require_ckpt:
            raise ConfigError(f"ckpt: missing; {app} needs ckpt=PATH for a learned model (only model=rule_based "
                              f"runs without one)")
        print(f"[{app}] no ckpt given: the network has RANDOM weights (useful for timing only)")
    if note := grid_sigma_note(cfg):
        print(f"[{app}] {note}")
    grid = grid_from_config(cfg)
    net_cfg = {k: v for k, v in OmegaConf.to_container(cfg.model.net, resolve=True).items() if k != "grid"}
    net = instantiate_with_grid(net_cfg, grid).eval()
    digest = hashlib.sha1(json.dumps(net_cfg, sort_keys=True).encode()).hexdigest()[:12]
    return net, grid, f"config:{net_cfg['_target_']}:{digest}"
