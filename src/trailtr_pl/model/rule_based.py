"""Rule-based trail-map baseline: centerlines from density ridges, without learning.

In the spirit of trail density mapping (Colling et al. 2022), per tile:

1. Direction windows. With ``merge_neighbour_bins`` (and at least 4 bins, so that neighbours are
   within 90 degrees) window j thresholds the mass of bins j-1 + j + j+1 and keeps the pixels whose
   mean trail heading there lies within 45 degrees of bin j's centre and is coherent: opposite lanes
   of a road and crossing roads fall apart, and a lane heading along a bin edge, whose mass two bins
   share, is not lost. Windows overlap, so each lane is found whole in one of them. Without merging,
   a pixel belongs to the bin with the most mass.
2. Skeleton. The thresholded mask of each bin (small holes filled) is skeletonised and traced into
   pixel paths (``skeleton_trace``), which are cut at forks.
3. Orientation. Each path is reversed when its tangents point against the local trail direction,
   the density-weighted mean of the bin-centre directions of the bins it was thresholded on.
4. Duplicates. Longest lines first, the parts of a line within ``cover_radius_m`` of a kept line heading
   the same way are dropped (a lane found again by the neighbouring window).
5. Linking. Bins cut a curved lane into pieces, and skeletonisation shortens each piece at its blunt
   ends, so a piece whose end lies close to, and points at, the start of another is joined to it.
6. Lines shorter than ``min_length_m`` are dropped, the rest resampled to m points by arc length and
   scored by the mean density under them, ``1 - exp(-mean / score_scale)``.

``RuleBasedExtractor`` wraps this in an ``nn.Module`` with the learned model's output dict, plus a
``valid`` mask because the number of lines varies per tile.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from scipy.ndimage import uniform_filter1d
from scipy.spatial.distance import cdist
from skimage.morphology import remove_small_holes, skeletonize
from torch import Tensor, nn

from trailtr_pl.data.raster import cell_centres_x, cell_centres_y
from trailtr_pl.data.tiles import Tile
from trailtr_pl.geometry import polyline_length, resample_polylines
from trailtr_pl.grid import GridSpec
from trailtr_pl.model.skeleton_trace import skeleton_paths

_PADDING_LOGIT = -30.0  # score ~1e-13 for padded slots: finite, so no NaN through sigmoid or losses
_SCORE_EPS = 1e-6
_MAX_WINDOW_COS = np.cos(np.pi / 4)
_MIN_COHERENCE = 0.6
# Vertices for the heading at a line end (about 2.5 m at 0.3 m cells): thinning bends the last few.
_HEADING_LOOKAHEAD = 8


@dataclass(frozen=True)
class RuleSettings:
    """Parameters of ``extract_centerlines``; lengths in metres, densities in grid units."""

    resolution_m: float  # the grid's cell size
    num_points: int  # points per line, m (the grid's)
    density_threshold: float = 0.5
    min_length_m: float = 3.0
    merge_neighbour_bins: bool = True
    max_hole_px: int = 16
    spur_length_m: float = 1.5
    smooth_window: int = 5
    cover_radius_m: float = 1.5
    link_gap_m: float = 4.0
    link_angle_deg: float | None = None
    score_scale: float = 2.0


@dataclass(frozen=True)
class _Line:
    """A traced line in tile metres with the density of each vertex."""

    xy: np.ndarray  # (K, 2) tile-frame metres, driving order
    density: np.ndarray  # (K,) support density at each vertex


def bin_centres(bins: int) -> np.ndarray:
    """(bins,) centre yaw of each direction bin; bin j covers (-pi + j 2pi/n, -pi + (j + 1) 2pi/n]."""
    return -np.pi + (np.arange(bins) + 0.5) * (2 * np.pi / bins)


def bin_groups(bins: int, merge_neighbour_bins: bool) -> np.ndarray:
    """(bins, G) int: the bins whose mass is thresholded for each bin (itself, then its neighbours)."""
    own = np.arange(bins)[:, None]
    if merge_neighbour_bins and bins >= 4:
        return np.concatenate([own, (own - 1) % bins, (own + 1) % bins], axis=1)
    return own


def _skeleton_to_border(mask: np.ndarray, *, pad_px: int) -> np.ndarray:
    """(H, W) bool -> its skeleton, with bands that leave the tile traced up to the border.

    A band cut off by the tile border has a blunt end there, which thinning would shorten by half the
    band width; thinning the mask continued beyond the border (edge padding) moves that end outside.
    """
    padded = np.pad(mask, pad_px, mode="edge")
    return skeletonize(padded)[pad_px:-pad_px, pad_px:-pad_px]


def _bin_masks(density: np.ndarray, settings: RuleSettings) -> np.ndarray:
    """(bins, H, W) density -> (bins, H, W) bool lane pixels of each direction bin (see module docstring)."""
    bins = density.shape[0]
    groups = bin_groups(bins, settings.merge_neighbour_bins)
    support = density[groups].sum(axis=1)  # (bins, H, W)
    if groups.shape[1] == 1:
        return (support > settings.density_threshold) & (np.argmax(density, axis=0) == np.arange(bins)[:, None, None])
    centres = bin_centres(bins)
    unit = np.stack([np.cos(centres), np.sin(centres)], axis=1)  # (bins, 2)
    flow = np.einsum("jghw,jgd->jdhw", density[groups], unit[groups])  # (bins, 2, H, W)
    along = np.einsum("jdhw,jd->jhw", flow, unit)
    speed = np.linalg.norm(flow, axis=1)
    # A window holds the pixels whose trails head, on average, within 45 degrees of its centre. Windows
    # of neighbouring bins overlap, so every lane is whole in one of them; its pieces found again near
    # another window's edge are removed by ``suppress_covered``. Coherence (|mean unit heading|) tells
    # a lane (>= cos 30 deg even on a bin edge) from opposing lanes mixed by the smoothing (cos 60 deg).
    inside = (along >= _MAX_WINDOW_COS * speed) & (speed >= _MIN_COHERENCE * support)
    return (support > settings.density_threshold) & inside


def _pixel_paths_per_bin(density: np.ndarray, settings: RuleSettings) -> list[tuple[int, np.ndarray]]:
    """(bins, H, W) density -> (bin, (K, 2) int64 pixel path) for every traced skeleton piece."""
    max_spur_px = int(round(settings.spur_length_m / settings.resolution_m))
    paths = []
    for j, mask in enumerate(_bin_masks(density, settings)):
        if not mask.any():
            continue
        mask = remove_small_holes(mask, max_size=settings.max_hole_px)
        paths += [(j, p) for p in skeleton_paths(_skeleton_to_border(mask, pad_px=max_spur_px + 4),
                                                 max_spur_px=max_spur_px) if len(p) >= 2]
    return paths


def _oriented_line(density: np.ndarray, groups: np.ndarray, centres: np.ndarray, bin_index: int,
                   pixels: np.ndarray, tile: Tile, smooth_window: int) -> _Line:
    """A pixel path -> smoothed metric line in the direction of the trails that made it."""
    rows, cols = pixels[:, 0], pixels[:, 1]
    xy = np.stack([cell_centres_x(tile, cols), cell_centres_y(tile, rows)], axis=1)
    closed = len(pixels) > 2 and np.array_equal(pixels[0], pixels[-1])
    if smooth_window > 1:
        # A loop is smoothed around its seam; an open path keeps its ends where they are.
        body = xy[:-1] if closed else xy
        body = uniform_filter1d(body, size=smooth_window, axis=0, mode="wrap" if closed else "nearest")
        xy = np.vstack([body, body[:1]]) if closed else body
    group = groups[bin_index]
    mass = density[group][:, rows, cols]  # (G, K)
    flow = mass.T @ np.stack([np.cos(centres[group]), np.sin(centres[group])], axis=1)  # (K, 2)
    tangent = np.gradient(xy, axis=0)
    if np.einsum("ij,ij->", tangent, flow) < 0:
        xy, mass = xy[::-1], mass[:, ::-1]
    return _Line(xy, mass.sum(axis=0))


def _unit(v: np.ndarray) -> np.ndarray:
    """(N, 2) vectors -> unit vectors (zero vectors stay zero)."""
    return v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-9)


def _true_runs(flags: np.ndarray) -> list[slice]:
    """(K,) bool -> slices of its maximal runs of True."""
    edges = np.flatnonzero(np.diff(np.r_[0, flags.astype(np.int8), 0]))
    return [slice(a, b) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def suppress_covered(lines: list[_Line], *, radius_m: float, min_vertices: int = 3) -> list[_Line]:
    """Longest lines first; drop the vertices of each line that lie within ``radius_m`` of a kept vertex
    heading the same way (within 60 degrees), keeping its uncovered runs as separate lines.
    """
    order = np.argsort([-polyline_length(line.xy) for line in lines], kind="stable")
    kept_xy, kept_heading = np.zeros((0, 2)), np.zeros((0, 2))
    result = []
    for index in order:
        line = lines[index]
        heading = _unit(np.gradient(line.xy, axis=0))
        covered = np.zeros(len(line.xy), dtype=bool)
        if len(kept_xy):
            close = cdist(line.xy, kept_xy) < radius_m
            covered = (close & (heading @ kept_heading.T > 0.5)).any(axis=1)
        runs = [run for run in _true_runs(~covered) if run.stop - run.start >= min_vertices]
        result += [_Line(line.xy[run], line.density[run]) for run in runs]
        kept_xy = np.vstack([kept_xy, *(line.xy[run] for run in runs)])
        kept_heading = np.vstack([kept_heading, *(heading[run] for run in runs)])
    return result


def _end_headings(lines: list[_Line]) -> tuple[np.ndarray, np.ndarray]:
    """Unit headings (N, 2) leaving each line's start and arriving at each line's end."""

    look = [min(_HEADING_LOOKAHEAD, len(line.xy) - 1) for line in lines]
    start = _unit(np.stack([line.xy[k] - line.xy[0] for line, k in zip(lines, look, strict=True)]))
    end = _unit(np.stack([line.xy[-1] - line.xy[-1 - k] for line, k in zip(lines, look, strict=True)]))
    return start, end


def link_lines(lines: list[_Line], *, gap_m: float, max_angle_deg: float) -> list[_Line]:
    """Join lines end to start where the end lies within ``gap_m`` of the start and both point the same way.

    Closest pairs first; each line gets at most one successor and one predecessor, and no chain closes
    on itself.
    """
    if len(lines) < 2:
        return lines
    starts = np.stack([line.xy[0] for line in lines])
    ends = np.stack([line.xy[-1] for line in lines])
    start_heading, end_heading = _end_headings(lines)
    cos_max = np.cos(np.radians(max_angle_deg))
    gap = starts[None, :, :] - ends[:, None, :]  # (end line i, start line k, 2)
    distance = cdist(ends, starts)
    aligned = end_heading @ start_heading.T >= cos_max
    # The gap itself must continue the end's heading, or a line would link to one running beside it.
    forward = np.einsum("ikd,id->ik", gap, end_heading) >= cos_max * distance - 1e-6
    candidate = (distance <= gap_m) & aligned & forward & ~np.eye(len(lines), dtype=bool)
    pred_i, succ_k = np.nonzero(candidate)
    successor = np.full(len(lines), -1)
    has_predecessor = np.zeros(len(lines), dtype=bool)
    chain = np.arange(len(lines))  # chain id per line, relabelled on every join (few lines per tile)
    for pair in np.argsort(distance[pred_i, succ_k], kind="stable"):
        i, k = pred_i[pair], succ_k[pair]
        if successor[i] >= 0 or has_predecessor[k] or chain[i] == chain[k]:
            continue
        successor[i], has_predecessor[k] = k, True
        chain[chain == chain[k]] = chain[i]
    linked = []
    for head in np.flatnonzero(~has_predecessor):
        members = [head]
        while successor[members[-1]] >= 0:
            members.append(successor[members[-1]])
        linked.append(_Line(np.vstack([lines[m].xy for m in members]),
                            np.concatenate([lines[m].density for m in members])))
    return linked


def extract_centerlines(density: np.ndarray, *, tile: Tile, settings: RuleSettings) -> tuple[np.ndarray, np.ndarray]:
    """Directed centerlines of one tile's trail grid.

    Args:
        density: (bins, H, W) direction channels (no speed channel), H, W = ``tile.shape``.
        tile: the tile geometry (only its size and resolution matter).

    Returns:
        lines (N, m, 2) float64 tile-frame metres in driving order and scores (N,) in (0, 1), sorted by
        decreasing score.
    """
    density = np.asarray(density, dtype=np.float64)
    if density.shape[1:] != tile.shape:
        raise ValueError(f"grid of shape {density.shape[1:]} does not match the tile's {tile.shape}")
    bins = density.shape[0]
    groups, centres = bin_groups(bins, settings.merge_neighbour_bins), bin_centres(bins)
    traced = [_oriented_line(density, groups, centres, j, pixels, tile, settings.smooth_window)
              for j, pixels in _pixel_paths_per_bin(density, settings)]
    # Pieces of one curve cut at a bin edge meet at about one bin width of heading change.
    link_angle = settings.link_angle_deg if settings.link_angle_deg is not None else 360.0 / bins + 15.0
    distinct = suppress_covered(traced, radius_m=settings.cover_radius_m)
    linked = link_lines(distinct, gap_m=settings.link_gap_m, max_angle_deg=min(link_angle, 120.0))
    kept = [line for line in linked if polyline_length(line.xy) >= settings.min_length_m]
    if not kept:
        return np.zeros((0, settings.num_points, 2)), np.zeros(0)
    lines = resample_polylines([line.xy for line in kept], settings.num_points)
    mean_density = np.array([line.density.mean() for line in kept])
    scores = 1.0 - np.exp(-mean_density / settings.score_scale)
    order = np.argsort(-scores, kind="stable")
    return lines[order], scores[order]


class RuleBasedExtractor(nn.Module):
    """Non-learning centerline extractor with the output dict of ``TrailTR``.

    ``forward(grid (B, C, H, W)) -> {"pred_points": (B, Q, m, 2) normalised (u along columns, v along
    rows), "pred_logits": (B, Q, 1), "valid": (B, Q) bool, "aux_outputs": []}`` with Q = ``max_lines``;
    padded slots have zero points and a very low logit. Densities are the grid's direction channels as
    the data module delivers them, so ``density_threshold`` and ``score_scale`` are in counts (or in
    log1p counts with ``normalise=log1p``).

    Args:
        grid: the tile grid (``GridSpec``): channel layout (bins, then the speed channel, which is
            ignored), tile geometry and points per line m.
        density_threshold: minimum (neighbour-merged) density of a lane pixel.
        min_length_m: shorter lines are dropped.
        max_lines: Q; the best-scoring lines are kept.
        merge_neighbour_bins, max_hole_px, spur_length_m, smooth_window, cover_radius_m, link_gap_m,
        link_angle_deg,
        score_scale: see ``RuleSettings`` and the module docstring.
    """

    def __init__(self, *, grid: GridSpec, density_threshold: float = 0.5,
                 min_length_m: float = 3.0, max_lines: int = 70, merge_neighbour_bins: bool = True,
                 max_hole_px: int = 16, spur_length_m: float = 1.5, smooth_window: int = 5,
                 cover_radius_m: float = 1.5, link_gap_m: float = 4.0, link_angle_deg: float | None = None,
                 score_scale: float = 2.0) -> None:
        super().__init__()
        if not isinstance(grid, GridSpec):
            raise TypeError(f"grid must be a GridSpec, got {type(grid).__name__}")
        self.grid = grid
        self.bins, self.speed_channel, self.max_lines = grid.bins, grid.speed_channel, max_lines
        self.tile = Tile.of_grid(grid)
        self.settings = RuleSettings(resolution_m=grid.resolution_m, num_points=grid.num_points,
                                     density_threshold=density_threshold, min_length_m=min_length_m,
                                     merge_neighbour_bins=merge_neighbour_bins, max_hole_px=max_hole_px,
                                     spur_length_m=spur_length_m, smooth_window=smooth_window,
                                     cover_radius_m=cover_radius_m, link_gap_m=link_gap_m,
                                     link_angle_deg=link_angle_deg, score_scale=score_scale)

    @torch.no_grad()
    def forward(self, grid: Tensor) -> dict:
        expected = self.bins + int(self.speed_channel)
        if grid.shape[1] != expected:
            raise ValueError(f"grid has {grid.shape[1]} channels, expected {expected} (bins + speed channel)")
        density = grid[:, :self.bins].detach().float().cpu().numpy()
        batch, m, q = grid.shape[0], self.settings.num_points, self.max_lines
        points = np.zeros((batch, q, m, 2), dtype=np.float32)
        logits = np.full((batch, q), _PADDING_LOGIT, dtype=np.float32)
        valid = np.zeros((batch, q), dtype=bool)
        for b in range(batch):
            lines, scores = extract_centerlines(density[b], tile=self.tile, settings=self.settings)
            n = min(len(lines), q)
            points[b, :n] = self.tile.normalise(lines[:n])
            clipped = np.clip(scores[:n], _SCORE_EPS, 1 - _SCORE_EPS)
            logits[b, :n] = np.log(clipped / (1 - clipped))
            valid[b, :n] = True
        return {"pred_points": torch.from_numpy(points).to(grid.device),
                "pred_logits": torch.from_numpy(logits).unsqueeze(-1).to(grid.device),
                "valid": torch.from_numpy(valid).to(grid.device),
                "aux_outputs": []}
