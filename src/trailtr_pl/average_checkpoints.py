"""Average the weights of ``train`` checkpoints: ``python -m trailtr_pl.average_checkpoints A.ckpt B.ckpt --out C.ckpt``.

Checkpoints of one training chain (the stages of ``sweeps/window_19200.sh``, which fine-tune each other's
weights) lie close enough in weight space that their mean is a network of its own, often steadier than
either end of the chain. The result is a checkpoint that ``evaluate``, ``predict`` and ``real_report``
read like any other (and ``init_weights`` can start from): the last input's run config and metadata,
with ``state_dict`` replaced by the element-wise mean of the inputs' and the optimiser and scheduler
states dropped (they belong to one run, not to the mean; such a file cannot be resumed with
``ckpt_path``). ``trailtr_averaged_from`` lists the inputs.

Floating-point tensors (weights, BatchNorm running statistics) are averaged in float64 and cast back;
integer ones (BatchNorm's ``num_batches_tracked``) are taken from the last input. The inputs must hold
the same network on the same grid: another key set, shape or dtype, or another ``model.net`` config or
GridSpec, is a CheckpointError naming both files and the first difference. The output is written to a
temporary file beside it and renamed into place, so an existing file there is replaced whole or not at all.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import torch

from trailtr_pl.checkpoint import checkpoint_grid, load_checkpoint_config
from trailtr_pl.cli import exit_on_user_errors
from trailtr_pl.errors import CheckpointError

__all__ = ["average_checkpoints", "average_state_dicts"]

# Per-run state that means nothing for an average of weights.
_RUN_STATE_KEYS = ("optimizer_states", "lr_schedulers", "callbacks", "loops")


def average_state_dicts(states: Sequence[Mapping[str, torch.Tensor]],
                        names: Sequence[str] | None = None) -> dict[str, torch.Tensor]:
    """Element-wise mean of state dicts with the same keys, shapes and dtypes.

    ``names`` (one per state, e.g. file paths) only label the errors. Floating tensors are averaged in
    float64 and cast back to their dtype; other tensors are taken from the last state.
    """
    if not states:
        raise CheckpointError("average_state_dicts: no state dicts given")
    labels = list(names) if names is not None else [f"state {i}" for i in range(len(states))]
    if len(labels) != len(states):
        raise ValueError(f"average_state_dicts: {len(states)} states but {len(labels)} names")
    first, first_label = states[0], labels[0]
    for state, label in zip(states[1:], labels[1:], strict=True):
        missing, extra = sorted(set(first) - set(state)), sorted(set(state) - set(first))
        if missing or extra:
            raise CheckpointError(f"{label}: other state keys than {first_label} (missing {missing[:5]}, "
                                  f"extra {extra[:5]})")
        for key, tensor in first.items():
            other = state[key]
            if other.shape != tensor.shape or other.dtype != tensor.dtype:
                raise CheckpointError(f"{label}: state_dict[{key!r}] is {other.dtype} {tuple(other.shape)}, "
                                      f"{first_label} has {tensor.dtype} {tuple(tensor.shape)}")
    averaged: dict[str, torch.Tensor] = {}
    for key, tensor in first.items():
        if tensor.is_floating_point():
            total = torch.zeros(tensor.shape, dtype=torch.float64)
            for state in states:
                total += state[key].to(torch.float64)
            averaged[key] = (total / len(states)).to(tensor.dtype)
        else:
            averaged[key] = states[-1][key].clone()
    return averaged


def _same_network(configs: Sequence[Mapping[str, Any]], paths: Sequence[Path]) -> None:
    """CheckpointError unless every run config has the first one's network config and GridSpec."""
    net0, grid0 = configs[0]["model"]["net"], checkpoint_grid(configs[0])
    for config, path in zip(configs[1:], paths[1:], strict=True):
        net, grid = config["model"]["net"], checkpoint_grid(config)
        if net != net0:
            differing = sorted(k for k in set(net) | set(net0) if net.get(k) != net0.get(k))
            first = differing[0]
            raise CheckpointError(f"{path}: model.net.{first}={net.get(first)!r}, {paths[0]} has "
                                  f"{net0.get(first)!r}; only checkpoints of one network can be averaged")
        if grid != grid0:
            raise CheckpointError(f"{path}: trained on grid {grid}, {paths[0]} on {grid0}; only checkpoints "
                                  f"of one grid can be averaged")


def average_checkpoints(ckpt_paths: Sequence[str | Path], out: str | Path) -> Path:
    """Write the weight average of ``ckpt_paths`` to ``out`` (atomically) and return its path."""
    paths = [Path(p) for p in ckpt_paths]
    if len(paths) < 2:
        raise CheckpointError(f"average_checkpoints: give at least two checkpoints, got {len(paths)}")
    out_path = Path(out)
    if out_path.resolve() in {p.resolve() for p in paths}:
        raise CheckpointError(f"--out {out_path}: is one of the inputs; write the average to another file")
    loaded = [load_checkpoint_config(p) for p in paths]
    configs = [config for config, _ in loaded]
    _same_network(configs, paths)
    states = [checkpoint["state_dict"] for _, checkpoint in loaded]
    averaged = average_state_dicts(states, [str(p) for p in paths])
    result = {k: v for k, v in loaded[-1][1].items() if k not in _RUN_STATE_KEYS}
    result["state_dict"] = averaged
    result["trailtr_averaged_from"] = [str(p) for p in paths]
    out_path.parent.mkdir(parents=True, exist_ok=True)
    staging = out_path.with_name(f".{out_path.name}.tmp-{os.getpid()}")
    try:
        torch.save(result, staging)
        os.replace(staging, out_path)
    finally:
        staging.unlink(missing_ok=True)
    return out_path


def main(argv: Sequence[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m trailtr_pl.average_checkpoints",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("ckpts", nargs="+", type=Path, help="two or more train checkpoints of one network")
    parser.add_argument("--out", type=Path, required=True, help="the averaged checkpoint to write")
    args = parser.parse_args(argv)
    path = exit_on_user_errors(average_checkpoints, args.ckpts, args.out)
    print(f"[average_checkpoints] mean of {len(args.ckpts)} checkpoints written to {path}")


if __name__ == "__main__":
    main()
