"""TrailTR: ResNet on the trail grid + MapTRv2 decoder predicting directed lane centerlines.

    grid (B, C, H, W) --Backbone--> feature levels (B, d, H_l, W_l)
    instance embeddings (Q, 2d) + point embeddings (m, 2d) --broadcast--> queries (Q, m, 2d)
        = [query_pos | content]; initial reference points sigmoid(Linear(query_pos)) (Q, m, 2)
    Decoder (6 layers) --> per layer points (B, Q, m, 2) normalised (u, v), hidden (B, Q, m, d)
    optional score head: Linear(mean over the m points) --> logits (B, Q, 1)
    optional dense head (training signal only): stride-4 stage C2 --> centerline + direction logits
    optional half-turn ensemble at inference: the tile and the tile turned by 180 degrees decoded as one
        batch, their lines fused (``half_turn``) --> 2Q slots, ``valid`` marks the filled ones
    optional ridge snapping, trail-support rescoring and Chamfer NMS at inference --> ``pred_points``,
        ``pred_logits``, ``valid`` (B, Q)

One-to-many training (MapTRv2 / H-DETR hybrid matching): in training an extra group of instance queries
shares all weights and is matched against the ground truth repeated k times (see ``SetCriterion``).
More positives per step speed up convergence; an attention mask keeps the two groups from seeing each
other so the one-to-one group behaves exactly as it will at inference, where the extra group is dropped.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from trailtr_pl.grid import GridSpec
from trailtr_pl.model.attention import sampling_frames
from trailtr_pl.model.backbone import Backbone
from trailtr_pl.model.decoder import Decoder, inverse_sigmoid
from trailtr_pl.model.half_turn import fuse_views, turn_grid, unturn_points
from trailtr_pl.model.postprocess import (
    chamfer_nms,
    normalise_by_tile_max,
    rescore,
    rescore_spacing,
    snap_to_ridge,
    trail_support,
)


class TrailTR(nn.Module):
    """Query-based centerline detector on a trail grid.

    Args:
        grid: the tile grid (``trailtr_pl.grid.GridSpec``): input channels C (direction bins + speed
            channel), points per centerline m, and the tile size that NMS distances and headings are
            measured in (metres per normalised unit).
        backbone: ``resnet18``, ``resnet34`` or ``resnet50``.
        backbone_weights: optional local ResNet state dict (nothing is downloaded).
        out_levels: ResNet stages fed to the decoder (3, 4, 5 = C3..C5).
        d_model, num_heads, num_layers, dim_feedforward, dropout: decoder figures (MapTRv2: 256, 8, 6, 512, 0.1).
        num_sampling_points: deformable-attention points per head and level.
        num_queries: one-to-one instance queries, the only ones used at inference.
        num_queries_one2many: extra instance queries used in training only (0 disables the branch).
        decoder_points: point queries per instance k (default: the grid's m). With k < m the decoder
            works on k points and each layer's k points are interpolated linearly to the m points that the
            loss, the post-processing and the metric see (``interpolation_matrix``). The decoder's cost
            grows with Q x k, and a Chamfer metric barely needs m points (GT cut to 10 points and back
            scores 99.8 AP against itself).
        score_head: predict one confidence logit per instance. Without it the output has no
            ``pred_logits`` and downstream scores are constant. Average precision needs a score: it sorts
            predictions from confident to unconfident and traces precision against recall along that order;
            with constant scores the order is the arbitrary query index, so the curve (and AP) measures
            nothing about confidence, and a fixed number of queries always emits all Q lines.
        dense_head: predict, from the stride-4 stage, a centerline mask and the lane direction (MapTRv2's
            auxiliary BEV segmentation, here on the trail grid): ``dense_logits`` (B, 1 + direction_bins,
            H/4, W/4), supervised by ``SetCriterion(weight_dense=...)``. Training signal only.
        direction_bins: direction classes of the dense head.
        nms_distance_m: at inference, drop a line within this Chamfer distance of a higher-scored line
            heading the same way (``postprocess.chamfer_nms``); None keeps every line (the paper).
        support_scale: at inference, multiply each score by the line's direction-matched trail support
            (``postprocess.rescore``; in grid units of density); None keeps the network's scores (the paper).
        ridge_search_m: at inference, move each point along its line's normal onto the direction-matched
            trail-density peak within +- this many metres (``postprocess.snap_to_ridge``), before rescoring
            and NMS; None keeps the decoder's points (the paper).
        ridge_rescore: with ridge snapping, also multiply each score by the fraction of the line's points
            that found a ridge (a line drawn across or beside the trails finds few).
        ridge_nearest_ratio: with ridge snapping, snap to the nearest density peak of at least this share
            of the window's highest instead of the highest (``snap_to_ridge(nearest_ratio=...)``); None:
            the highest.
        ridge_fill_gaps: with ridge snapping, a point that found no ridge moves with its line's points
            that did (the shift interpolated along the line) instead of staying put
            (``snap_to_ridge(fill_gaps=True)``).
        spacing_penalty: at inference, after NMS, multiply each score by exp(-penalty x the coefficient of
            variation of the line's segment lengths) (``postprocess.rescore_spacing``); None: off.
        tile_score_power: at inference, after NMS, divide each tile's scores by its top score to this power
            (0 to 1; ``postprocess.normalise_by_tile_max``); None: off.
        half_turn_ensemble: at inference, also decode each tile turned by 180 degrees and fuse the two
            views' lines (``half_turn.fuse_views``: pairs within ``half_turn_pair_m`` are averaged, lone
            lines keep half their score), before the steps above. Doubles inference cost; needs the score
            head and an even number of direction bins (or 1).
    """

    def __init__(
        self,
        *,
        grid: GridSpec,
        backbone: str = "resnet50",
        backbone_weights: str | None = None,
        out_levels: tuple[int, ...] | list[int] = (3, 4, 5),
        d_model: int = 256,
        num_heads: int = 8,
        num_layers: int = 6,
        dim_feedforward: int = 512,
        dropout: float = 0.1,
        num_sampling_points: int = 4,
        num_queries: int = 70,
        num_queries_one2many: int = 300,
        decoder_points: int | None = None,
        score_head: bool = True,
        dense_head: bool = False,
        direction_bins: int = 8,
        nms_distance_m: float | None = None,
        support_scale: float | None = None,
        ridge_search_m: float | None = None,
        ridge_rescore: bool = False,
        ridge_nearest_ratio: float | None = None,
        ridge_fill_gaps: bool = False,
        spacing_penalty: float | None = None,
        tile_score_power: float | None = None,
        half_turn_ensemble: bool = False,
        half_turn_pair_m: float = 1.5,
    ) -> None:
        super().__init__()
        if half_turn_ensemble and not score_head:
            raise ValueError("half_turn_ensemble needs score_head=true: fusion weighs the two views by score")
        if half_turn_ensemble and grid.bins % 2 and grid.bins > 1:
            raise ValueError(f"half_turn_ensemble needs an even number of direction bins (or 1), got {grid.bins}")
        self.half_turn_ensemble = bool(half_turn_ensemble)
        self.half_turn_pair_m = float(half_turn_pair_m)
        self.d_model = d_model
        self.nms_distance_m = None if nms_distance_m is None else float(nms_distance_m)
        self.support_scale = None if support_scale is None else float(support_scale)
        self.ridge_search_m = None if ridge_search_m is None else float(ridge_search_m)
        self.ridge_rescore = bool(ridge_rescore)
        self.ridge_nearest_ratio = None if ridge_nearest_ratio is None else float(ridge_nearest_ratio)
        self.ridge_fill_gaps = bool(ridge_fill_gaps)
        if self.ridge_nearest_ratio is not None and not 0.0 < self.ridge_nearest_ratio <= 1.0:
            raise ValueError(f"ridge_nearest_ratio must lie in (0, 1] (or be None), got {ridge_nearest_ratio}")
        self.spacing_penalty = None if spacing_penalty is None else float(spacing_penalty)
        self.tile_score_power = None if tile_score_power is None else float(tile_score_power)
        if self.tile_score_power is not None and not 0.0 <= self.tile_score_power <= 1.0:
            raise ValueError(f"tile_score_power must lie in [0, 1] (or be None), got {tile_score_power}")
        if not isinstance(grid, GridSpec):
            raise TypeError(f"grid must be a GridSpec, got {type(grid).__name__}")
        self.grid = grid
        self.direction_channels = grid.bins
        self.register_buffer("tile_metres", torch.tensor(grid.metres_per_unit), persistent=False)
        self.num_queries, self.num_queries_one2many = num_queries, num_queries_one2many
        self.backbone = Backbone(
            name=backbone,
            in_channels=grid.channels,
            d_model=d_model,
            out_levels=out_levels,
            weights=backbone_weights,
        )
        self.decoder = Decoder(
            num_layers=num_layers,
            d_model=d_model,
            num_heads=num_heads,
            dim_feedforward=dim_feedforward,
            dropout=dropout,
            num_levels=len(out_levels),
            num_sampling_points=num_sampling_points,
        )
        self.instance_embed = nn.Embedding(num_queries + num_queries_one2many, 2 * d_model)
        self.decoder_points = grid.num_points if decoder_points is None else int(decoder_points)
        if not 2 <= self.decoder_points <= grid.num_points:
            raise ValueError(f"decoder_points must lie in [2, {grid.num_points}] (the grid's num_points), "
                             f"got {decoder_points}")
        self.point_embed = nn.Embedding(self.decoder_points, 2 * d_model)
        self.register_buffer("point_upsample", interpolation_matrix(self.decoder_points, grid.num_points),
                             persistent=False)
        self.reference_points = nn.Linear(d_model, 2)
        self.score_heads = None
        if score_head:
            self.score_heads = nn.ModuleList(nn.Linear(d_model, 1) for _ in range(num_layers))
            prior = 0.01  # focal-loss prior: start every query as "probably background"
            for head in self.score_heads:
                nn.init.constant_(head.bias, -math.log((1 - prior) / prior))
        self.dense_head = None
        if dense_head:
            width = self.backbone.stage_channels[0]
            self.dense_head = nn.Sequential(nn.Conv2d(width, width, 3, padding=1), nn.ReLU(),
                                            nn.Conv2d(width, 1 + direction_bins, 1))
            nn.init.constant_(self.dense_head[-1].bias[0], -math.log((1 - 0.05) / 0.05))  # lanes are sparse

    def group_mask(self, device: torch.device | None = None) -> Tensor:
        """(Q_all, Q_all) bool, True where the one-to-one and one-to-many groups would see each other."""
        group = torch.arange(self.num_queries + self.num_queries_one2many, device=device) >= self.num_queries
        return group[:, None] != group[None, :]

    def forward(self, grid: Tensor) -> dict:
        """grid (B, C, H, W) -> dict with ``pred_points`` (B, Q, m, 2) normalised (u, v), ``pred_logits``
        (B, Q, 1) if the score head is on, ``aux_outputs`` (earlier layers, same keys) and, in training with
        one-to-many queries, ``one2many`` (same structure for the extra queries); with the dense head
        ``dense_logits``; at inference with NMS ``valid`` (B, Q) bool, and with any post-processing ``raw``
        (the decoder's own ``pred_points`` / ``pred_logits``, which the loss is computed on)."""
        if not self.training and self.half_turn_ensemble:
            both = self.decode(torch.cat([grid, turn_grid(grid, self.direction_channels)]))
            outputs = self.fuse_half_turn(both, grid.shape[0])
        else:
            outputs = self.decode(grid)
        if not self.training:
            self.postprocess(grid, outputs)
        return outputs

    def decode(self, grid: Tensor) -> dict:
        """The network proper: grid (B, C, H, W) -> ``forward``'s dict without any post-processing."""
        B = grid.shape[0]
        features, stages = self.backbone.forward_stages(grid)
        frames = sampling_frames(tuple(grid.shape[-2:]), [tuple(f.shape[-2:]) for f in features],
                                 self.backbone.strides, grid.device)
        with_one2many = self.training and self.num_queries_one2many > 0
        num = self.num_queries + (self.num_queries_one2many if with_one2many else 0)
        queries = self.instance_embed.weight[:num, None] + self.point_embed.weight[None]  # (Q, m, 2d)
        pos, content = queries.split(self.d_model, dim=-1)
        reference = self.reference_points(pos).sigmoid()  # (Q, m, 2)
        expand = (B, -1, -1, -1)
        mask = self.group_mask(grid.device) if with_one2many else None
        hidden, points = self.decoder(
            content.expand(expand), pos.expand(expand), reference.expand(expand), features, mask, frames
        )
        layers = []
        for i, (h, p) in enumerate(zip(hidden, points, strict=True)):
            if self.decoder_points != self.grid.num_points:  # (B, Q, k, 2) -> (B, Q, m, 2)
                p = torch.einsum("mk,bqkc->bqmc", self.point_upsample, p)
            out = {"pred_points": p}
            if self.score_heads is not None:
                out["pred_logits"] = self.score_heads[i](h.mean(dim=2))
            layers.append(out)
        outputs = _split_layers(layers, slice(0, self.num_queries))
        if with_one2many:
            outputs["one2many"] = _split_layers(layers, slice(self.num_queries, num))
        if self.dense_head is not None:
            outputs["dense_logits"] = self.dense_head(stages[2])
            outputs["grid_size"], outputs["dense_stride"] = tuple(grid.shape[-2:]), self.backbone.stage_strides[0]
        return outputs

    @torch.no_grad()
    def fuse_half_turn(self, both: dict, B: int) -> dict:
        """``decode`` of [tiles; turned tiles] (2B) -> the tiles' outputs with fused lines (B, 2Q) and
        ``valid``; everything else (``raw``, the loss's inputs) is the unturned view's own."""
        first = {k: v[:B] if isinstance(v, Tensor) else v for k, v in both.items() if k != "aux_outputs"}
        first["aux_outputs"] = [{k: v[:B] for k, v in layer.items()} for layer in both["aux_outputs"]]
        scores = both["pred_logits"].squeeze(-1).sigmoid()
        points, fused, valid = fuse_views(both["pred_points"][:B], scores[:B], unturn_points(both["pred_points"][B:]),
                                          scores[B:], self.tile_metres, max_distance_m=self.half_turn_pair_m)
        fused = torch.where(valid, fused, torch.zeros_like(fused))
        raw = {"pred_points": first["pred_points"], "pred_logits": first["pred_logits"]}
        return {**first, "pred_points": points, "pred_logits": inverse_sigmoid(fused, eps=1e-12)[..., None],
                "valid": valid, "raw": raw}

    @torch.no_grad()
    def postprocess(self, grid: Tensor, outputs: dict) -> None:
        """Ridge snapping, then rescoring, then NMS, then shape and tile rescoring (each when on), in place."""
        raw = outputs.get("raw") or {k: outputs[k] for k in ("pred_points", "pred_logits") if k in outputs}
        ridge_share = None  # (B, Q) share of each line's points on a ridge, when it rescores
        if self.ridge_search_m is not None:
            outputs["pred_points"], on_ridge = snap_to_ridge(grid, outputs["pred_points"], self.direction_channels,
                                                             self.tile_metres, search_m=self.ridge_search_m,
                                                             nearest_ratio=self.ridge_nearest_ratio,
                                                             fill_gaps=self.ridge_fill_gaps)
            ridge_share = on_ridge.float().mean(-1) if self.ridge_rescore else None
        if "pred_logits" in outputs and (self.support_scale is not None or ridge_share is not None):
            scores = outputs["pred_logits"].squeeze(-1).sigmoid()
            if self.support_scale is not None:
                support = trail_support(grid, outputs["pred_points"], self.direction_channels, self.tile_metres)
                scores = rescore(scores, support, self.support_scale)
            if ridge_share is not None:
                scores = scores * ridge_share
            outputs["pred_logits"] = inverse_sigmoid(scores, eps=1e-12)[..., None]
        if self.nms_distance_m is not None:
            kept = self.suppress(outputs)
            outputs["valid"] = kept & outputs["valid"] if "valid" in outputs else kept
        if "pred_logits" in outputs and (self.spacing_penalty is not None or self.tile_score_power is not None):
            scores = outputs["pred_logits"].squeeze(-1).sigmoid()
            if self.spacing_penalty is not None:
                scores = rescore_spacing(scores, outputs["pred_points"] * self.tile_metres, self.spacing_penalty)
            if self.tile_score_power is not None:
                scores = normalise_by_tile_max(scores, outputs.get("valid"), self.tile_score_power)
            outputs["pred_logits"] = inverse_sigmoid(scores, eps=1e-12)[..., None]
        if any(outputs[k] is not v for k, v in raw.items()):
            outputs["raw"] = raw

    @torch.no_grad()
    def suppress(self, outputs: dict) -> Tensor:
        """(B, Q) bool: the lines that survive Chamfer NMS in each tile."""
        lines = outputs["pred_points"] * self.tile_metres
        if "pred_logits" in outputs:
            scores = outputs["pred_logits"].squeeze(-1)
        else:  # constant scores: query order decides, as it does for AP
            scores = -torch.arange(lines.shape[1], device=lines.device, dtype=lines.dtype).expand(lines.shape[:2])
        return torch.stack([chamfer_nms(lines[b], scores[b], max_distance_m=self.nms_distance_m)
                            for b in range(len(lines))])


def interpolation_matrix(k: int, m: int) -> Tensor:
    """(m, k) weights that resample k points, equally spaced in their index, to m points the same way:
    output j lies at j / (m - 1) of the way along, between its two neighbouring inputs, by linear
    interpolation (each row sums to 1; the first and last points are kept)."""
    position = torch.linspace(0, k - 1, m, dtype=torch.float64)
    left = position.floor().long().clamp(max=k - 2)
    frac = position - left
    weights = torch.zeros(m, k, dtype=torch.float64)
    rows = torch.arange(m)
    weights[rows, left] = 1 - frac
    weights[rows, left + 1] += frac
    return weights.float()


def _split_layers(layers: list[dict], queries: slice) -> dict:
    """Per-layer dicts -> last layer's tensors (restricted to ``queries``) plus ``aux_outputs``."""
    picked = [{k: v[:, queries] for k, v in layer.items()} for layer in layers]
    return {**picked[-1], "aux_outputs": picked[:-1]}
