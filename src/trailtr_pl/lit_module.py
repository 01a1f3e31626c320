"""LightningModule: the TrailTR network, its set criterion, CenterlineAP and the optimiser.

A batch (see ``data.collate``) holds ``grid`` (B, C, H, W), ``gt_points_norm`` (list of (N_b, m, 2) in
[0, 1]), ``gt_points`` (list of (N_b, m, 2) tile metres) and ``mask`` (B, H, W). The network returns
normalised points; the metric is computed in tile metres, as MapTR does.
"""

from __future__ import annotations

import math
from typing import Any

import lightning as L
import torch
from torch import Tensor, nn

from trailtr_pl.grid import GridSpec
from trailtr_pl.metrics import CenterlineAP
from trailtr_pl.model.postprocess import predictions_in_metres


class TrailTRModule(L.LightningModule):
    """Trains ``net`` with ``criterion``; validates and tests with plain, directed and masked Chamfer AP.

    Args:
        net: the centerline detector (``trailtr_pl.model.trailtr.TrailTR`` or compatible).
        criterion: set criterion mapping (outputs, targets) to a dict of losses with a ``loss`` total;
            None for a model with nothing to learn (the rule-based baseline), which is only validated
            and tested (no loss is logged).
        lr, weight_decay: AdamW (MapTRv2: 6e-4, 0.01).
        backbone_lr_mult: learning-rate factor of parameters under ``net.backbone`` (MapTRv2: 0.1).
        warmup_steps, warmup_start_factor: linear warmup from ``lr * warmup_start_factor``.
        min_lr_ratio: the cosine schedule ends at ``lr * min_lr_ratio``.
        grid: the tile grid: its tile size turns normalised points into metres, its resolution is the
            cell of the metric's trail mask.
        num_preview_tiles: validation tiles drawn to TensorBoard every validation epoch.
        fused_optimizer: AdamW's fused kernel (CPU and CUDA) instead of its per-parameter loop. The
            network has 192 parameter tensors, and on a 2-core CPU the loop took 51 ms of a 0.49 s
            step where the fused kernel takes 9 ms. Same update rule; the last float digits differ.
    """

    def __init__(self, *, net: nn.Module, criterion: nn.Module | None, grid: GridSpec, lr: float = 6e-4,
                 weight_decay: float = 0.01, backbone_lr_mult: float = 0.1, warmup_steps: int = 500,
                 warmup_start_factor: float = 1 / 3, min_lr_ratio: float = 1e-3, num_preview_tiles: int = 4,
                 fused_optimizer: bool = True) -> None:
        super().__init__()
        # Hyperparameters stay plain data (checkpoints load with weights_only=True); the run config,
        # stored beside them, holds the grid.
        self.save_hyperparameters(ignore=["net", "criterion", "grid"])
        self.net = net
        self.criterion = criterion
        self.grid = grid
        self.tile_size_m = grid.tile_size_m
        self.val_ap = CenterlineAP(directed=True, use_mask=True, mask_resolution=grid.resolution_m, oracle=True)
        self.test_ap = CenterlineAP(directed=True, use_mask=True, mask_resolution=grid.resolution_m)
        self._preview: dict[str, Any] | None = None
        # The resolved run config, set by ``train``; saved into checkpoints so that a checkpoint alone
        # rebuilds its network (see ``trailtr_pl.checkpoint``).
        self.run_config: dict[str, Any] | None = None

    def on_save_checkpoint(self, checkpoint: dict[str, Any]) -> None:
        if self.run_config is not None:
            checkpoint["trailtr_config"] = self.run_config

    def forward(self, grid: Tensor) -> dict[str, Any]:
        return self.net(grid)

    def _step_losses(self, batch: dict[str, Any], outputs: dict[str, Any]) -> dict[str, Tensor]:
        targets = [{"points": points.to(self.device, torch.float32)} for points in batch["gt_points_norm"]]
        return self.criterion(outputs, targets)

    def training_step(self, batch: dict[str, Any], batch_idx: int) -> Tensor:
        if self.criterion is None:
            raise RuntimeError(f"{type(self.net).__name__} has no criterion: there is nothing to train")
        outputs = self.net(batch["grid"])
        losses = self._step_losses(batch, outputs)
        batch_size = batch["grid"].shape[0]
        self.log("train/loss", losses["loss"], prog_bar=True, batch_size=batch_size)
        self.log_dict({f"train/{k}": v for k, v in losses.items() if k != "loss"}, batch_size=batch_size)
        return losses["loss"]

    def _evaluate(self, batch: dict[str, Any], metric: CenterlineAP, stage: str) -> dict[str, Any]:
        outputs = self.net(batch["grid"])
        if self.criterion is not None:
            losses = self._step_losses(batch, {**outputs, **outputs.get("raw", {})})  # the decoder's own output
            self.log(f"{stage}/loss", losses["loss"], batch_size=batch["grid"].shape[0], sync_dist=True)
        preds = predictions_in_metres(outputs, self.grid)
        targets = [{"lines": points.to(self.device), "mask": mask}
                   for points, mask in zip(batch["gt_points"], batch["mask"], strict=True)]
        metric.update(preds, targets)
        return outputs

    def validation_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        outputs = self._evaluate(batch, self.val_ap, "val")
        if batch_idx == 0 and self.hparams.num_preview_tiles > 0:
            n = self.hparams.num_preview_tiles
            self._preview = {"batch": {k: batch[k][:n] for k in ("grid", "gt_points")},
                             "preds": predictions_in_metres({k: v[:n] for k, v in outputs.items()
                                                             if k in ("pred_points", "pred_logits", "valid")}, self.grid)}

    def test_step(self, batch: dict[str, Any], batch_idx: int) -> None:
        self._evaluate(batch, self.test_ap, "test")

    def _log_metric(self, metric: CenterlineAP, stage: str) -> None:
        results = metric.compute()
        # Counts are logged too, so a reader can tell an AP of 0 from an empty split.
        for key, value in results.items():
            # The metric has already gathered every process's states, so no further sync is needed.
            self.log(f"{stage}/{key}", float(value), prog_bar=key == "AP", sync_dist=False)
        metric.reset()

    def on_validation_epoch_end(self) -> None:
        self._log_metric(self.val_ap, "val")
        if self._preview is not None and not self.trainer.sanity_checking:
            self._log_preview()
        self._preview = None

    def on_test_epoch_end(self) -> None:
        self._log_metric(self.test_ap, "test")

    def _log_preview(self) -> None:
        from trailtr_pl.visualise import draw_predictions

        experiment = getattr(self.logger, "experiment", None)
        if experiment is None or not hasattr(experiment, "add_figure"):
            return
        batch, preds = self._preview["batch"], self._preview["preds"]
        for i in range(batch["grid"].shape[0]):
            figure = draw_predictions(grid=batch["grid"][i].float().cpu().numpy(),
                                      gt_lines=batch["gt_points"][i].cpu().numpy(),
                                      pred_lines=preds[i]["lines"].detach().float().cpu().numpy(),
                                      pred_scores=preds[i]["scores"].detach().float().cpu().numpy(),
                                      tile_size_m=self.tile_size_m)
            experiment.add_figure(f"val_tiles/{i}", figure, global_step=self.global_step, close=True)

    def configure_optimizers(self) -> dict[str, Any]:
        backbone = [p for n, p in self.net.named_parameters() if n.startswith("backbone.") and p.requires_grad]
        rest = [p for n, p in self.net.named_parameters() if not n.startswith("backbone.") and p.requires_grad]
        lr = self.hparams.lr
        optimizer = torch.optim.AdamW([{"params": rest, "lr": lr},
                                       {"params": backbone, "lr": lr * self.hparams.backbone_lr_mult}],
                                      lr=lr, weight_decay=self.hparams.weight_decay,
                                      fused=self.hparams.fused_optimizer)
        total = max(int(self.trainer.estimated_stepping_batches), 1)
        schedule = warmup_cosine(total_steps=total, warmup_steps=min(self.hparams.warmup_steps, total // 2),
                                 warmup_start_factor=self.hparams.warmup_start_factor,
                                 min_lr_ratio=self.hparams.min_lr_ratio)
        scheduler = torch.optim.lr_scheduler.LambdaLR(optimizer, schedule)
        return {"optimizer": optimizer, "lr_scheduler": {"scheduler": scheduler, "interval": "step"}}


def warmup_cosine(*, total_steps: int, warmup_steps: int, warmup_start_factor: float, min_lr_ratio: float):
    """Learning-rate factor per step: linear warmup, then cosine decay to ``min_lr_ratio``."""

    def factor(step: int) -> float:
        if step < warmup_steps:
            return warmup_start_factor + (1 - warmup_start_factor) * step / max(warmup_steps, 1)
        progress = min((step - warmup_steps) / max(total_steps - warmup_steps, 1), 1.0)
        return min_lr_ratio + (1 - min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * progress))

    return factor
