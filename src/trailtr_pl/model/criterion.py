"""TrailTR training loss: Hungarian matching, then focal + point L1 + edge direction (MapTRv2).

For every decoder layer (last and auxiliary) and both query groups:

    loss_cls = w_cls * sum_q focal(logit_q, matched_q) / num_gt     (only with a score head)
               or, with ``quality_scale_m``, varifocal(logit_q, quality_q): the matched target is
               quality_q = exp(-chamfer_q / quality_scale_m), so a 3 m-off match is not trained to be as
               confident as a perfect one, and scores rank lines by how well they fit (VarifocalNet)
    loss_pts = w_pts * sum_matched sum_{k,c} |p - g|   / num_gt      normalised coordinates
    loss_dir = w_dir * sum_matched sum_k (1 - cos(e_k(p), e_k(g))) / num_gt, e_k = point_{k+1} - point_k

Directions are compared in metres: on a 60 m x 30 m tile, a normalised step (du, dv) is (60 du, 30 dv) m,
so angles measured in normalised units would be skewed. Sums per instance divided by the number of GT
lines follow MapTR (mmdet losses with ``avg_factor=num_total_pos``). The one-to-many group is matched
against every GT line repeated k times and its terms are scaled by ``one2many_weight``; with
``one2many_max_fill`` a tile of N lines repeats them only floor(fill * Q_o2m / N) times (at least once, at
most k), so that its copies leave negatives in the group instead of overflowing it.

With a dense head (``dense_logits``, see ``TrailTR``) one more term, on the last output only:

    loss_dense = w_dense * (BCE + Dice of the centerline cells + BCE of the direction classes on them)

where the targets are the GT lines drawn into the stride-4 cells they pass through.
"""

from __future__ import annotations

import torch
import torch.distributed as dist
import torch.nn.functional as F
from torch import Tensor, nn
from torchvision.ops import sigmoid_focal_loss

from trailtr_pl.grid import GridSpec
from trailtr_pl.metrics.functional import chamfer_distance
from trailtr_pl.model.headings import heading_bins
from trailtr_pl.model.matcher import HungarianMatcher


class SetCriterion(nn.Module):
    """
    Args:
        matcher: assignment of queries to GT lines; default ``HungarianMatcher()`` (costs 2 focal, 5 L1).
        grid: the tile grid, whose tile size measures edge directions in metres.
        weight_cls, weight_pts, weight_dir: loss weights (MapTRv2: 2, 5, 0.005).
        focal_alpha, focal_gamma: focal loss parameters.
        one2many_repeats: k, how often the GT is repeated for the one-to-many group.
        one2many_weight: lambda, scale of every one-to-many term.
        one2many_max_fill: at most this share of the one-to-many queries become positives per tile
            (None: always k copies, MapTRv2).
        quality_scale_m: None for binary classification targets (MapTRv2); else the metres of Chamfer
            distance at which the matched target falls to 1/e, trained with the varifocal loss.
        varifocal_alpha: weight of the negatives' varifocal term (VarifocalNet: 0.75).
        weight_dense: weight of the dense-head loss (used only when the outputs have ``dense_logits``).
    """

    def __init__(
        self,
        *,
        matcher: HungarianMatcher | None = None,
        grid: GridSpec,
        weight_cls: float = 2.0,
        weight_pts: float = 5.0,
        weight_dir: float = 0.005,
        focal_alpha: float = 0.25,
        focal_gamma: float = 2.0,
        one2many_repeats: int = 6,
        one2many_weight: float = 1.0,
        one2many_max_fill: float | None = None,
        quality_scale_m: float | None = None,
        varifocal_alpha: float = 0.75,
        weight_dense: float = 1.0,
    ) -> None:
        super().__init__()
        self.matcher = matcher if matcher is not None else HungarianMatcher()
        self.register_buffer("metres", torch.tensor(grid.metres_per_unit), persistent=False)
        self.weight_cls, self.weight_pts, self.weight_dir = weight_cls, weight_pts, weight_dir
        self.focal_alpha, self.focal_gamma = focal_alpha, focal_gamma
        self.one2many_repeats, self.one2many_weight = one2many_repeats, one2many_weight
        self.one2many_max_fill = one2many_max_fill
        self.quality_scale_m, self.varifocal_alpha = quality_scale_m, varifocal_alpha
        self.weight_dense = weight_dense

    def forward(self, outputs: dict, targets: list[dict]) -> dict[str, Tensor]:
        """outputs: the model dict; targets: B dicts ``{"points": (N_b, m, 2)}`` normalised.

        Returns weighted terms ``loss_cls``, ``loss_pts``, ``loss_dir`` (last layer), ``d{i}.loss_*``
        (auxiliary layer i), ``o2m.``-prefixed copies for the one-to-many group, and ``loss``, their sum.
        """
        losses = self._branch(outputs, targets, prefix="", weight=1.0)
        if "one2many" in outputs:
            queries = outputs["one2many"]["pred_points"].shape[1]
            repeated = [{"points": t["points"].repeat(self.repeats(len(t["points"]), queries), 1, 1)}
                        for t in targets]
            losses |= self._branch(outputs["one2many"], repeated, prefix="o2m.", weight=self.one2many_weight)
        if "dense_logits" in outputs:
            losses["loss_dense"] = self.weight_dense * self._dense(outputs, targets)
        losses["loss"] = torch.stack(list(losses.values())).sum()
        return losses

    def repeats(self, num_lines: int, queries: int) -> int:
        """How often a tile's ``num_lines`` GT lines are repeated for ``queries`` one-to-many queries."""
        if self.one2many_max_fill is None or num_lines == 0:
            return self.one2many_repeats
        fitting = int(self.one2many_max_fill * queries // num_lines)
        return max(1, min(self.one2many_repeats, fitting))

    def _dense(self, outputs: dict, targets: list[dict]) -> Tensor:
        logits = outputs["dense_logits"]  # (B, 1 + D, h, w)
        lane, direction = dense_targets([t["points"] for t in targets], tuple(logits.shape[-2:]),
                                        outputs["grid_size"], outputs["dense_stride"], logits.shape[1] - 1,
                                        self.metres)
        lane_logit = logits[:, 0]
        loss = F.binary_cross_entropy_with_logits(lane_logit, lane)
        p = lane_logit.sigmoid()
        loss = loss + 1 - (2 * (p * lane).sum() + 1) / (p.sum() + lane.sum() + 1)  # Dice: sparse positives
        on_lane = lane.bool()
        if on_lane.any():
            dir_logits = logits[:, 1:].permute(0, 2, 3, 1)[on_lane]  # (cells, D)
            loss = loss + F.binary_cross_entropy_with_logits(dir_logits, direction.permute(0, 2, 3, 1)[on_lane])
        return loss

    def _branch(self, outputs: dict, targets: list[dict], prefix: str, weight: float) -> dict[str, Tensor]:
        num_gt = _global_count(sum(len(t["points"]) for t in targets), outputs["pred_points"].device)
        losses = {}
        layers = [("", outputs)] + [(f"d{i}.", aux) for i, aux in enumerate(outputs.get("aux_outputs", []))]
        for name, layer in layers:
            for key, value in self._layer(layer, targets, num_gt).items():
                losses[f"{prefix}{name}{key}"] = weight * value
        return losses

    def _layer(self, outputs: dict, targets: list[dict], num_gt: Tensor) -> dict[str, Tensor]:
        indices = self.matcher(outputs, targets)
        device = outputs["pred_points"].device
        batch = torch.cat([torch.full_like(q, b) for b, (q, _) in enumerate(indices)]).to(device)
        query = torch.cat([q for q, _ in indices]).to(device)
        pred = outputs["pred_points"][batch, query]  # (M, m, 2) matched predictions
        gt = torch.cat(
            [t["points"][g.to(t["points"].device)] for t, (_, g) in zip(targets, indices, strict=True)]
        ).to(pred)
        losses = {}
        if "pred_logits" in outputs:
            logits = outputs["pred_logits"]  # (B, Q, 1)
            labels = torch.zeros_like(logits)
            if self.quality_scale_m is None:
                labels[batch, query] = 1.0
                cls = sigmoid_focal_loss(
                    logits, labels, alpha=self.focal_alpha, gamma=self.focal_gamma, reduction="sum"
                )
            else:
                with torch.no_grad():
                    chamfer = chamfer_distance(pred * self.metres, gt * self.metres)  # (M,) metres
                    labels[batch, query] = torch.exp(-chamfer / self.quality_scale_m)[:, None].to(labels)
                cls = varifocal_loss(logits, labels, alpha=self.varifocal_alpha, gamma=self.focal_gamma)
            losses["loss_cls"] = self.weight_cls * cls / num_gt
        losses["loss_pts"] = self.weight_pts * (pred - gt).abs().sum() / num_gt
        # Edge vectors in metres; the tile offset cancels in a difference, only the scale matters.
        pred_edges = (pred[:, 1:] - pred[:, :-1]) * self.metres
        gt_edges = (gt[:, 1:] - gt[:, :-1]) * self.metres
        cosine = F.cosine_similarity(pred_edges, gt_edges, dim=-1, eps=1e-6)  # (M, m-1)
        losses["loss_dir"] = self.weight_dir * (1.0 - cosine).sum() / num_gt
        return losses


def varifocal_loss(logits: Tensor, quality: Tensor, alpha: float = 0.75, gamma: float = 2.0) -> Tensor:
    """Summed varifocal loss (Zhang et al. 2021): BCE towards the soft target ``quality``, weighted by the
    target itself on positives (quality > 0) and by alpha * p^gamma on negatives, so the many easy
    negatives are down-weighted as in focal loss while positives are not."""
    p = logits.sigmoid()
    weight = torch.where(quality > 0, quality, alpha * p.detach().pow(gamma))
    return (F.binary_cross_entropy_with_logits(logits, quality, reduction="none") * weight).sum()


@torch.no_grad()
def dense_targets(lines: list[Tensor], size: tuple[int, int], grid_size: tuple[int, int], stride: int,
                  directions: int, metres: Tensor, samples_per_point: int = 4) -> tuple[Tensor, Tensor]:
    """Draw GT lines into a dense stride-s map whose cell (i, j) sits on input pixel (s i, s j).

    Args:
        lines: per tile (N_b, m, 2) normalised (u, v) GT points.
        size: (h, w) of the dense map; grid_size: (H, W) of the input grid; stride: s.
        directions: direction classes; class c covers headings (-pi + c 2pi/D, -pi + (c + 1) 2pi/D].
        metres: (2,) tile width and height, so headings are measured in metres.
    Returns:
        lane (B, h, w) float, 1 on every cell a line passes through; direction (B, D, h, w) float,
        multi-hot: every heading class of the lines through the cell.
    """
    h, w = size
    H, W = grid_size
    B = len(lines)
    device = metres.device
    lane = torch.zeros(B, h, w, device=device)
    direction = torch.zeros(B, directions, h, w, device=device)
    for b, points in enumerate(lines):
        if len(points) == 0:
            continue
        points = points.to(device, torch.float32)
        m = points.shape[1]
        dense = F.interpolate(points.transpose(1, 2), size=(m - 1) * samples_per_point + 1, mode="linear",
                              align_corners=True).transpose(1, 2)  # (N, K, 2)
        step = (dense[:, 1:] - dense[:, :-1]) * metres
        heading = torch.atan2(step[..., 1], step[..., 0])  # (N, K-1)
        cls = heading_bins(heading, directions)
        mid = (dense[:, 1:] + dense[:, :-1]) / 2
        col = torch.round((mid[..., 0] * W - 0.5) / stride).long()
        row = torch.round((mid[..., 1] * H - 0.5) / stride).long()
        inside = (col >= 0) & (col < w) & (row >= 0) & (row < h)
        row, col, cls = row[inside], col[inside], cls[inside]
        lane[b, row, col] = 1.0
        direction[b, cls, row, col] = 1.0
    return lane, direction


def _global_count(count: int, device: torch.device) -> Tensor:
    """Number of GT lines per process, averaged over DDP processes, at least 1 (so empty tiles give 0 loss)."""
    num = torch.tensor(float(count), device=device)
    if dist.is_available() and dist.is_initialized():
        dist.all_reduce(num)
        num = num / dist.get_world_size()
    return num.clamp(min=1.0)
