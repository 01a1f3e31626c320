"""Rebuild a trained network from a checkpoint alone.

``train`` stores the resolved run config in every checkpoint (key ``trailtr_config``), so ``evaluate``
and ``predict`` need nothing but the ``.ckpt`` file to know the architecture, the grid settings (bins,
speed channel, sigma) and the tile geometry the network was trained with.

Checkpoints are read with ``torch.load(weights_only=True)``: tensors, numbers, strings and plain
containers only (all a ``train`` checkpoint holds), so a crafted file cannot run code while it loads.
"""

from __future__ import annotations

import pickle
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from hydra.utils import instantiate
from torch import nn


class CheckpointError(ValueError):
    """A checkpoint that cannot be turned back into a network."""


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
INFERENCE_OPTIONS = ("nms_distance_m", "support_scale", "ridge_search_m", "ridge_rescore")


def inference_overrides(cfg: Any) -> dict[str, Any]:
    """The ``inference`` mapping of an evaluate / predict config as a plain dict ({} when absent)."""
    from omegaconf import OmegaConf

    inference = cfg.get("inference")
    return dict(OmegaConf.to_container(inference, resolve=True)) if inference else {}


def load_net(ckpt_path: str | Path, inference: Mapping[str, Any] | None = None) -> tuple[nn.Module, dict[str, Any]]:
    """The trained network in eval mode, and the run config it was trained with.

    ``inference`` overrides post-processing arguments (keys of ``INFERENCE_OPTIONS``; null switches one off);
    the returned config records the values the network now runs with.
    """
    config, checkpoint = load_checkpoint_config(ckpt_path)
    for key, value in (inference or {}).items():
        if key not in INFERENCE_OPTIONS:
            raise CheckpointError(f"inference.{key}: not an inference-time option; choose from "
                                  f"{', '.join(INFERENCE_OPTIONS)}")
        if config["model"]["net"].get("_target_", "").rsplit(".", 1)[-1] != "TrailTR":
            raise CheckpointError(f"inference.{key}: the checkpoint's network "
                                  f"{config['model']['net'].get('_target_')} has no post-processing options")
        config["model"]["net"][key] = value
    net: nn.Module = instantiate(config["model"]["net"])
    prefix = "net."
    state = {k[len(prefix):]: v for k, v in checkpoint["state_dict"].items() if k.startswith(prefix)}
    missing, unexpected = net.load_state_dict(state, strict=False)
    if missing or unexpected:
        raise CheckpointError(f"checkpoint {ckpt_path} does not fit its own config: missing {missing[:5]}, "
                              f"unexpected {unexpected[:5]}")
    return net.eval(), config
