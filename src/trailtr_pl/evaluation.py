"""Tile-level evaluation shared by ``evaluate`` and ``tune_rule_based``: the reported metric, the
predictions of a batch in tile metres, and the printed table."""

from __future__ import annotations

from typing import Any

import torch
from torch import nn

from trailtr_pl.grid import GridSpec
from trailtr_pl.metrics import CenterlineAP
from trailtr_pl.model.postprocess import predictions_in_metres


def centerline_metric(grid: GridSpec) -> CenterlineAP:
    """The metric ``evaluate`` reports: plain, directed, masked and oracle-ranked AP (mask cells of the
    grid's resolution)."""
    return CenterlineAP(directed=True, use_mask=True, mask_resolution=grid.resolution_m, oracle=True)


def batch_predictions(net: nn.Module, batch: dict[str, Any], grid: GridSpec,
                      device: torch.device) -> tuple[list[dict[str, torch.Tensor]], list[dict[str, torch.Tensor]]]:
    """(predictions, targets) of one batch of tiles, in tile metres, as ``CenterlineAP.update`` takes them."""
    preds = predictions_in_metres(net(batch["grid"].to(device)), grid)
    targets = [{"lines": lines.to(device), "mask": mask.to(device)}
               for lines, mask in zip(batch["gt_points"], batch["mask"], strict=True)]
    return preds, targets


def format_results(results: dict[str, float], title: str) -> str:
    rows = [("plain", ""), ("directed", "_directed"), ("masked", "_masked"), ("oracle", "_oracle")]
    header = f"{'AP (%)':<10}{'mean':>8}{'@0.5':>8}{'@1.0':>8}{'@1.5':>8}"
    lines = [title, header]
    for name, suffix in rows:
        if f"AP{suffix}" not in results:
            continue
        values = [results[f"AP{suffix}"]] + [results[f"AP{suffix}@{t}"] for t in ("0.5", "1.0", "1.5")]
        lines.append(f"{name:<10}" + "".join(f"{100 * v:>8.1f}" for v in values))
    gt_tiles = f" in {int(results['tiles_with_gt'])} of {int(results['tiles'])} tiles" if "tiles_with_gt" in results else ""
    lines.append(f"GT lines {int(results['num_gt'])}{gt_tiles}, predictions {int(results['num_pred'])}")
    return "\n".join(lines)
