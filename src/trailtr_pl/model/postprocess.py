"""Post-processing of network outputs: lines in tile metres, trail-support rescoring, Chamfer NMS, ridge snapping.

``predictions_in_metres`` turns the output dict of any centerline network (``TrailTR``,
``RuleBasedExtractor``) into per-tile lines in tile metres and scores, as the metric, ``evaluate`` and
map inference take them (DETR keeps its PostProcess next to the model in the same way).

Rescoring: a line drawn where no trail drove, or against the traffic, has no evidence in the grid the
network was given. ``trail_support`` reads the direction channels under each predicted point (the bin of
the line's own heading and its two neighbours), and ``rescore`` multiplies the score by the mean of
1 - exp(-support / scale) along the line.

A query decoder trained with one-to-one matching should emit each lane once, but a young model often
draws the same lane with two queries; the lower-scored copy is then a false positive at every AP
threshold. Suppression compares lines with the metric's own distance (symmetric Chamfer, in metres)
and only lines heading the same way, so the opposite lane of a narrow road is never suppressed.

Ridge snapping: the decoder places a line to within a metre or so, but the trail density it was given
peaks on the lane centre to within centimetres. ``snap_to_ridge`` moves every point along its line's
normal to the peak of the direction-matched density within a short search window, the way a
rule-based extractor would place it, and leaves a point alone where no trail drove.

Shape and tile rescoring, after NMS: the decoder is trained on evenly resampled GT, so a line whose
points bunch up or spread out is one it is unsure of; ``spacing_unevenness`` (the coefficient of
variation of a line's segment lengths) separates true from false lines about as well as the score
does. ``rescore_spacing`` multiplies the score by exp(-penalty * unevenness). AP pools the lines of every
tile, but a tile unlike the training tiles (sparse trails, another lane layout) lowers every score in
it at once; ``normalise_by_tile_max`` divides a tile's scores by its top score to a power between 0
(off) and 1 (every tile's best line scores 1), which keeps each tile's own order.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor

from trailtr_pl.grid import GridSpec
from trailtr_pl.model.headings import heading_bins, point_headings


def predictions_in_metres(outputs: dict, grid: GridSpec) -> list[dict[str, Tensor]]:
    """Model output dict -> one ``{"lines": (Q, m, 2) tile metres, "scores": (Q,)}`` per tile.

    Without a score head every prediction scores 1: AP then ranks them in query order.
    """
    points = outputs["pred_points"]  # (B, Q, m, 2) normalised
    scale = points.new_tensor(grid.metres_per_unit)
    lines = points * scale - scale / 2
    valid = outputs.get("valid")  # (B, Q) bool, from models that emit a varying number of lines
    if "pred_logits" in outputs:
        scores = outputs["pred_logits"].squeeze(-1).sigmoid()  # (B, Q)
    else:
        scores = points.new_ones(points.shape[:2])
    if valid is None:
        return [{"lines": lines[b], "scores": scores[b]} for b in range(points.shape[0])]
    return [{"lines": lines[b][valid[b]], "scores": scores[b][valid[b]]} for b in range(points.shape[0])]


def trail_support(grid: Tensor, points: Tensor, bins: int, tile_size_m: Tensor) -> Tensor:
    """Direction-matched trail density under every predicted point.

    Args:
        grid: (B, C, H, W), direction channels first (bin j: headings (-pi + j 2pi/n, -pi + (j+1) 2pi/n]).
        points: (B, Q, m, 2) normalised (u, v). bins: direction channels n.
        tile_size_m: (2,) metres per unit of u and v, so headings are measured in metres.
    Returns:
        (B, Q, m): the density of the bin of the line's heading at each point plus its two neighbours
        (one neighbour each side covers a heading near a bin edge); all bins when n < 3.
    """
    own = heading_bins(point_headings(points * tile_size_m), bins)  # (B, Q, m)
    return matched_density(grid, points, own, bins)


def matched_density(grid: Tensor, points: Tensor, own_bin: Tensor, bins: int) -> Tensor:
    """Density of bins ``own_bin`` - 1 .. + 1 (all bins when n < 3) at points (B, *S, 2) normalised (u, v).

    ``own_bin`` (B, *S) long; returns (B, *S). Bilinear between cell centres, 0 outside the tile.
    """
    B, shape = points.shape[0], points.shape[1:-1]
    flat = points.reshape(B, -1, 1, 2) * 2 - 1
    density = F.grid_sample(grid[:, :bins], flat, mode="bilinear", padding_mode="zeros",
                            align_corners=False).view(B, bins, -1)
    if bins < 3:
        return density.sum(1).view(B, *shape)
    own = own_bin.reshape(B, 1, -1)
    total = sum(density.gather(1, (own + shift) % bins) for shift in (-1, 0, 1))
    return total.view(B, *shape)


def point_normals(lines_m: Tensor) -> Tensor:
    """(..., m, 2) metres -> (..., m, 2) unit left normals of the central-difference tangents."""
    padded = torch.cat([lines_m[..., :1, :], lines_m, lines_m[..., -1:, :]], dim=-2)
    tangent = F.normalize(padded[..., 2:, :] - padded[..., :-2, :], dim=-1, eps=1e-6)
    return torch.stack([-tangent[..., 1], tangent[..., 0]], dim=-1)


def snap_to_ridge(grid: Tensor, points: Tensor, bins: int, tile_size_m: Tensor, *, search_m: float,
                  step_m: float = 0.1, min_density: float = 1e-3,
                  nearest_ratio: float | None = None, fill_gaps: bool = False) -> tuple[Tensor, Tensor]:
    """Move every point along its line's normal onto a direction-matched trail-density peak in a window.

    Args:
        grid: (B, C, H, W), direction channels first. points: (B, Q, m, 2) normalised (u, v).
        bins: direction channels n. tile_size_m: (2,) metres per unit of u and v.
        search_m: the window, +- this many metres along the normal.
        step_m: spacing of the density samples in the window; the peak is refined between samples by a
            parabola through the best sample and its neighbours.
        min_density: a point whose window peaks below this (no trail in its direction) stays put.
        nearest_ratio: None: the window's highest sample is the peak. A ratio r in (0, 1]: the peak is
            the local maximum nearest to the point among those at least r x the window's highest. On a
            road of parallel same-direction lanes the highest peak may belong to the next lane, and
            points of one line then snap to different lanes (a zigzag); the nearest one keeps the lane.
        fill_gaps: a point that found no ridge takes the shift interpolated linearly between the nearest
            points of its line that did (the nearest one's beyond the last), instead of staying put. A
            line that lies a little further off at one end than the window reaches then moves as a whole
            instead of bending back at the end; a line with no point on a ridge stays put.
    Returns:
        (B, Q, m, 2) the moved points, normalised; (B, Q, m) bool, True where a point found a ridge (the
        fraction of a line's points on a ridge is evidence that the line is a lane, used for rescoring).
    """
    metres = points * tile_size_m
    normal = point_normals(metres)  # (B, Q, m, 2)
    own = heading_bins(point_headings(metres), bins)  # (B, Q, m)
    half = max(1, round(search_m / step_m))
    offsets = torch.arange(-half, half + 1, device=points.device, dtype=points.dtype) * step_m  # (K,)
    window = metres[..., None, :] + offsets[:, None] * normal[..., None, :]  # (B, Q, m, K, 2)
    profile = matched_density(grid, window / tile_size_m, own[..., None].expand(-1, -1, -1, len(offsets)), bins)
    best, peak = profile.max(dim=-1)  # (B, Q, m)
    if nearest_ratio is not None:
        if not 0.0 < nearest_ratio <= 1.0:
            raise ValueError(f"nearest_ratio must lie in (0, 1] (or be None), got {nearest_ratio}")
        centre_samples = profile[..., 1:-1]
        # Rising into the sample and not rising after it: one sample per plateau, never the window edges.
        local_max = (centre_samples > profile[..., :-2]) & (centre_samples >= profile[..., 2:])
        local_max &= centre_samples >= nearest_ratio * best[..., None]
        distance = torch.where(local_max, offsets[1:-1].abs(), torch.full_like(centre_samples, float("inf")))
        nearest = distance.argmin(dim=-1) + 1  # (B, Q, m); a window without a local maximum gives 1
        found = local_max.any(dim=-1)
        # No interior local maximum means the density rises to an edge: the edge stands in, and stays put.
        peak = torch.where(found, nearest, peak)
        best = torch.where(found, profile.gather(-1, nearest[..., None]).squeeze(-1), best)
    inner = peak.clamp(1, len(offsets) - 2)
    left, centre, right = (profile.gather(-1, (inner + d)[..., None]).squeeze(-1) for d in (-1, 0, 1))
    curvature = left - 2 * centre + right
    vertex = torch.where(curvature < 0, 0.5 * (left - right) / curvature.clamp(max=-1e-12), torch.zeros_like(centre))
    shift = offsets[inner] + vertex.clamp(-0.5, 0.5) * step_m
    # A peak on the window's edge means the density still rises outside it (another lane, or a point too
    # far off to trust the guess): such points stay put, as do points without trail in their direction.
    on_ridge = (best > min_density) & (peak == inner)
    shift = torch.where(on_ridge, shift, torch.zeros_like(shift))
    if fill_gaps:
        shift = fill_along_line(shift, on_ridge)
    return (metres + shift[..., None] * normal) / tile_size_m, on_ridge


def fill_along_line(values: Tensor, known: Tensor) -> Tensor:
    """(..., m) values where ``known`` (..., m) bool, linearly interpolated along the last axis elsewhere.

    Beyond the first or last known entry the nearest known value is repeated; a row with no known entry
    keeps its values.
    """
    m = values.shape[-1]
    index = torch.arange(m, device=values.device).expand_as(values)
    # Nearest known index at or before each entry (-1: none), and at or after it (m: none).
    before = torch.where(known, index, torch.full_like(index, -1)).cummax(dim=-1).values
    after = torch.where(known, index, torch.full_like(index, m)).flip(-1).cummin(dim=-1).values.flip(-1)
    has_before, has_after = before >= 0, after < m
    left = values.gather(-1, before.clamp(min=0))
    right = values.gather(-1, after.clamp(max=m - 1))
    span = (after - before).clamp(min=1).to(values.dtype)
    between = left + (right - left) * (index - before).to(values.dtype) / span
    filled = torch.where(has_before & has_after, between, torch.where(has_before, left, right))
    return torch.where(known | ~(has_before | has_after), values, filled)


def rescore(scores: Tensor, support: Tensor, scale: float) -> Tensor:
    """(B, Q) scores times the mean over the m points of 1 - exp(-support / scale), support (B, Q, m)."""
    return scores * (1 - torch.exp(-support.clamp(min=0) / scale)).mean(-1)


def spacing_unevenness(lines_m: Tensor) -> Tensor:
    """(..., m, 2) -> (...): standard deviation over mean of the m - 1 segment lengths (0: evenly spaced)."""
    lengths = (lines_m[..., 1:, :] - lines_m[..., :-1, :]).norm(dim=-1)
    return lengths.std(dim=-1, unbiased=False) / lengths.mean(dim=-1).clamp(min=1e-6)


def rescore_spacing(scores: Tensor, lines_m: Tensor, penalty: float) -> Tensor:
    """(B, Q) scores times exp(-penalty * spacing_unevenness) of their lines (B, Q, m, 2) in metres."""
    return scores * torch.exp(-penalty * spacing_unevenness(lines_m))


def normalise_by_tile_max(scores: Tensor, valid: Tensor | None, power: float) -> Tensor:
    """(B, Q) scores divided by the top valid score of their tile to ``power`` (0 to 1, so scores stay <= 1).

    ``valid`` (B, Q) bool or None (all valid); a tile without a valid line keeps its scores.
    """
    if not 0.0 <= power <= 1.0:
        raise ValueError(f"tile score power must lie in [0, 1], got {power}")
    candidates = scores if valid is None else torch.where(valid, scores, torch.zeros_like(scores))
    top = candidates.max(dim=-1, keepdim=True).values
    return torch.where(top > 0, scores / top.clamp(min=1e-12) ** power, scores)


def densify(lines: Tensor, num_points: int) -> Tensor:
    """(..., m, 2) -> (..., num_points, 2) by linear interpolation along the point index (both ends kept).

    Not arc-length resampling: the decoder's points are roughly evenly spaced, and NMS only needs the gaps
    between a line's points to be small against the suppression distance.
    """
    shape = lines.shape
    flat = lines.reshape(-1, shape[-2], 2).transpose(1, 2)  # (N, 2, m)
    dense = F.interpolate(flat, size=num_points, mode="linear", align_corners=True)
    return dense.transpose(1, 2).reshape(*shape[:-2], num_points, 2)


def pairwise_chamfer(lines: Tensor) -> Tensor:
    """(Q, S, 2) -> (Q, Q) symmetric Chamfer distance (mean nearest-point distance both ways, halved)."""
    d = torch.cdist(lines.flatten(0, 1), lines.flatten(0, 1)).view(len(lines), lines.shape[1], len(lines), -1)
    nearest = d.min(dim=3).values.mean(dim=1)  # (Q, Q): mean over i's points of the distance to line j
    return (nearest + nearest.T) / 2


def pairwise_heading_cosine(lines: Tensor) -> Tensor:
    """(Q, S, 2) -> (Q, Q) cosine between the lines' overall directions (first to last point)."""
    chord = F.normalize(lines[:, -1] - lines[:, 0], dim=-1, eps=1e-6)
    return chord @ chord.T


def chamfer_nms(lines: Tensor, scores: Tensor, *, max_distance_m: float, dense_points: int = 40) -> Tensor:
    """Greedy NMS of one tile's lines in score order.

    Args:
        lines: (Q, m, 2) tile metres. scores: (Q,).
        max_distance_m: a line within this Chamfer distance of a higher-scored kept line heading the same
            way (direction cosine > 0) is suppressed.
    Returns:
        (Q,) bool, True for kept lines.
    """
    Q = len(lines)
    keep = torch.zeros(Q, dtype=torch.bool, device=lines.device)
    if Q == 0:
        return keep
    dense = densify(lines.detach().float(), dense_points)
    close = (pairwise_chamfer(dense) < max_distance_m) & (pairwise_heading_cosine(dense) > 0)
    order = scores.detach().argsort(descending=True, stable=True).tolist()
    close = close.cpu()
    kept: list[int] = []
    for i in order:
        if not kept or not bool(close[i, kept].any()):
            kept.append(i)
    keep[kept] = True
    return keep
